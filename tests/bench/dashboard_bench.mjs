// The dashboard's benchmark, by hand (not a test): real swarms with their
// dashboard open in headless Chromium (Debian's, driven by playwright-core
// from tests/e2e), each figure beside a baseline taken in the same command.
//   FLOTILLA_BIN=build/default/bin/flotilla node tests/bench/dashboard_bench.mjs [--quick | --case=N]
// For each swarm: frames painted per second (against the browser's own
// frame rate on an empty page, measured first), pose-to-paint latency (the
// world stamps its clock into every pose block; the page relates its clock
// to the monitor's, which is the same host's, by ping), bytes per second to
// the one client, and the CPU of the monitor beside the world's.
import { spawn, execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync, rmSync, existsSync } from 'node:fs';
import { join, dirname, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from '../e2e/node_modules/playwright-core/index.mjs';

const here = dirname(fileURLToPath(import.meta.url));
const src = resolve(here, '../..');
const bin = process.env.FLOTILLA_BIN ?? join(src, 'build/default/bin/flotilla');
if (!existsSync(bin)) throw new Error(`no flotilla at ${bin}: set FLOTILLA_BIN`);
const quick = process.argv.includes('--quick');
const windowS = quick ? 8 : 15;
const tick = Number(String(execFileSync('getconf', ['CLK_TCK'])).trim()) || 100;  // /proc's CPU time unit

async function browser() {
  return chromium.launchPersistentContext(mkdtempSync('/tmp/flotilla-bench-chromium-'), {
    executablePath: '/usr/bin/chromium', headless: true, viewport: { width: 1400, height: 900 },
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
async function until(what, f, ms) {
  const t0 = Date.now();
  for (;;) {
    const v = await f();
    if (v) return v;
    if (Date.now() - t0 > ms) throw new Error(`timed out waiting for ${what}`);
    await sleep(200);
  }
}

function cpuTicks(pid) {
  try {
    const f = readFileSync(`/proc/${pid}/stat`, 'utf8');
    const rest = f.slice(f.lastIndexOf(')') + 2).split(' ');
    return Number(rest[11]) + Number(rest[12]);  // utime + stime
  } catch { return 0; }
}
function pids(dir) {
  const m = {};
  for (const line of readFileSync(join(dir, 'processes.txt'), 'utf8').split('\n')) {
    const [name, pid] = line.split(' ');
    if (name) m[name] = Number(pid);
  }
  return m;
}
const q = (v, p) => { const s = [...v].sort((a, b) => a - b); return s.length ? s[Math.min(s.length - 1, Math.floor(p * s.length))] : NaN; };

// The browser's frame rate on an empty page: the ceiling of any dashboard.
async function baselineFps(ctx) {
  const page = await ctx.newPage();
  await page.setContent('<canvas></canvas>');
  const fps = await page.evaluate(() => new Promise((done) => {
    let n = 0; const t0 = performance.now();
    const f = () => { n++; if (performance.now() - t0 < 3000) requestAnimationFrame(f); else done(n * 1000 / (performance.now() - t0)); };
    requestAnimationFrame(f);
  }));
  await page.close();
  return fps;
}

function scenario(dir, { robots, tank, perProcess, poseRate, rtf, discovery }) {
  const radius = 0.6 * Math.sqrt(robots / 24);  // the paper's density
  const text = `name: "bench ${robots}"
target_file: "${join(src, 'deploy/targets/chain6.textproto')}"
synthesis { algorithm: "rgs" smax: 2 }
modules: ${robots}
seed: 1
${tank ? `world: "tank"\ntank { radius_m: ${radius.toFixed(3)} }` : ''}
agents { retry_s: 2 latch_timeout_s: 60 link { delay: "0" } }
swarm { real_time_factor: ${rtf} robots_per_process: ${perProcess} pose_rate_hz: ${poseRate} discovery_timeout_s: 120 ${discovery ? `discovery: "${discovery}"` : ''} }
stop { target_yield: 0 time_limit_s: 1000000 }
`;
  const p = join(dir, `bench-${robots}.textproto`);
  writeFileSync(p, text);
  return p;
}

async function measure(ctx, name, opts, fpsCeiling) {
  const dir = mkdtempSync('/tmp/flotilla-bench-');
  const run = spawn(bin, ['run', scenario(dir, opts), '--out', join(dir, 'run'), '--domain', '51', '--dashboard=0',
    '--wall-limit', String(opts.wall ?? 240)], { stdio: ['ignore', 'pipe', 'pipe'] });
  let output = '';
  run.stdout.on('data', (d) => { output += d; });
  run.stderr.on('data', (d) => { output += d; });
  const ended = new Promise((r) => run.on('exit', r));
  try {
    const url = await until('the dashboard', () => output.match(/dashboard (http:\S+)/)?.[1], 60000);
    const page = await ctx.newPage();
    await page.goto(url);
    await until('the swarm running', () => page.evaluate((n) => window.flotilla.state.robots.count === n &&
      window.flotilla.state.run?.state === 'running', opts.robots), 180000);
    await sleep(3000);  // settle
    const p = pids(join(dir, 'run'));
    const before = await page.evaluate(() => ({ ...flotilla.stats, ...flotilla.view.timing, lat: flotilla.stats.latencyMs.length, t: performance.now() }));
    const cpu0 = { monitor: cpuTicks(p.monitor), world: cpuTicks(p.world) };
    await sleep(windowS * 1000);
    const after = await page.evaluate(() => ({ ...flotilla.stats, ...flotilla.view.timing, lat: flotilla.stats.latencyMs.slice(-2000),
      n: flotilla.stats.latencyMs.length, t: performance.now() }));
    const cpu1 = { monitor: cpuTicks(p.monitor), world: cpuTicks(p.world) };
    const s = (after.t - before.t) / 1000;
    if (process.env.FLOTILLA_BENCH_DEBUG) {
      console.log(JSON.stringify(await page.evaluate(() => ({ clock: flotilla.clock, lat: flotilla.stats.latencyMs.slice(-30) }))));
    }
    const lat = after.lat.slice(-(after.n - before.lat));
    const lag = after.monitorLagMs.slice(-lat.length);
    const r = {
      name,
      fps: (after.paints - before.paints) / s,
      frames: (after.frames - before.frames) / s,
      kBps: (after.bytes - before.bytes) / s / 1024,
      latP50: q(lat, 0.5), latP99: q(lat, 0.99), lagP50: q(lag, 0.5),
      monitorCpu: (cpu1.monitor - cpu0.monitor) / tick / s * 100,
      worldCpu: (cpu1.world - cpu0.world) / tick / s * 100,
    };
    r.fpsRatio = r.fps / fpsCeiling;
    // Where the page's main thread went, in ms per second.
    r.busy = Object.fromEntries(['drawMs', 'robotsMs', 'bondsMs', 'binaryMs', 'textMs', 'slowMs'].map((k) => [k, (after[k] - before[k]) / s]));
    await page.close();
    return r;
  } finally {
    run.kill('SIGTERM');
    await ended;
    rmSync(dir, { recursive: true, force: true });
  }
}

const ctx = await browser();
const ceiling = await baselineFps(ctx);
console.log(`browser frame rate on an empty page (baseline): ${ceiling.toFixed(1)} /s`);
const cases = [
  ['1,000 robots, tank (10 processes x 100), poses 60/s', { robots: 1000, tank: true, perProcess: 100, poseRate: 60, rtf: 2 }],
  ['10,000 robots, tank (20 processes x 500), poses 10/s', { robots: 10000, tank: true, perProcess: 500, poseRate: 10, rtf: 1, wall: 400 }],
  ['100 robot processes, well-mixed (hub discovery)', { robots: 100, tank: false, perProcess: 1, poseRate: 10, rtf: 50 }],
];
const results = [];
const only = process.argv.find((a) => a.startsWith('--case='))?.slice(7);
for (const [name, opts] of only ? cases.filter((_, i) => String(i + 1) === only) : quick ? cases.slice(0, 1) : cases) {
  try {
    const r = await measure(ctx, name, opts, ceiling);
    results.push(r);
    console.log(`${name}: ${r.fps.toFixed(1)} frames painted/s (${(r.fpsRatio * 100).toFixed(0)} % of the baseline), ` +
      `${r.frames.toFixed(1)} frames received/s, pose-to-paint p50 ${r.latP50.toFixed(1)} ms (p99 ${r.latP99.toFixed(1)} ms; ` +
      `${r.lagP50.toFixed(1)} ms of it until the monitor made the scene), ` +
      `${r.kBps.toFixed(0)} KiB/s to the client, monitor CPU ${r.monitorCpu.toFixed(1)} % of a core (world ${r.worldCpu.toFixed(1)} %); ` +
      `the page's main thread per second: ${Object.entries(r.busy).map(([k, v]) => `${k.replace('Ms', '')} ${v.toFixed(0)} ms`).join(', ')}`);
  } catch (e) {
    console.log(`${name}: failed: ${e.message}`);
  }
}
await ctx.close();
console.log('\n| swarm | painted /s (of baseline) | pose-to-paint p50 (p99) | to the client | monitor CPU (world) |');
console.log('|---|---|---|---|---|');
for (const r of results) {
  console.log(`| ${r.name} | ${r.fps.toFixed(0)} (${(r.fpsRatio * 100).toFixed(0)} %) | ${Number.isFinite(r.latP50) ? `${r.latP50.toFixed(0)} ms (${r.latP99.toFixed(0)} ms)` : '–'} | ${r.kBps.toFixed(0)} KiB/s | ${r.monitorCpu.toFixed(0)} % (${r.worldCpu.toFixed(0)} %) |`);
}
