// `flotilla replay` in Debian's Chromium (playwright-core): a real run's
// recording served with a timeline; seeking changes the view to that
// moment (the sub-assemblies, and the tracker's yield equal to the world's
// then), a step goes to the next rule event, play moves on; a recording cut
// short says what it lost and still plays. Run by ctest with FLOTILLA_BIN
// and FLOTILLA_E2E_OUT; its swarm on DDS domain 26, the replay published
// (--publish) on 207.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { mkdirSync, mkdtempSync, rmSync, existsSync, readFileSync, writeFileSync, statSync } from 'node:fs';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = dirname(fileURLToPath(import.meta.url));
const bin = process.env.FLOTILLA_BIN;
const out = process.env.FLOTILLA_E2E_OUT ?? join(here, 'output');
assert.ok(bin && existsSync(bin), `FLOTILLA_BIN (${bin}) must name the flotilla program`);
mkdirSync(out, { recursive: true });

function start(args) {
  const p = spawn(bin, args, { stdio: ['ignore', 'pipe', 'pipe'] });
  p.output = '';
  p.stdout.on('data', (d) => { p.output += d; });
  p.stderr.on('data', (d) => { p.output += d; });
  p.ended = new Promise((resolve) => p.on('exit', (code) => resolve(code)));
  return p;
}

async function until(what, f, ms = 30000) {
  const t0 = Date.now();
  for (;;) {
    const v = await f();
    if (v) return v;
    if (Date.now() - t0 > ms) throw new Error(`timed out waiting for ${what}`);
    await new Promise((r) => setTimeout(r, 100));
  }
}

const urlIn = (p) => p.output.match(/(http:\/\/127\.0\.0\.1:\d+\/\S*)/)?.[1];
const state = (page) => page.evaluate(() => ({
  replay: window.flotilla.state.run?.replay, yield: window.flotilla.state.run?.yield,
  worldYield: window.flotilla.state.run?.world_yield, assemblies: window.flotilla.state.assemblies.list.length,
  robots: window.flotilla.state.robots.count, hello: window.flotilla.state.hello?.world,
}));

async function browser() {
  return chromium.launchPersistentContext(mkdtempSync('/tmp/flotilla-chromium-'), {
    executablePath: '/usr/bin/chromium', headless: true, viewport: { width: 1400, height: 900 },
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
}

test('a recording replays with a timeline: seek, step, play', { timeout: 300000 }, async () => {
  const dir = mkdtempSync('/tmp/flotilla-e2e-replay-');
  const ctx = await browser();
  let replay;
  try {
    const run = start(['run', join(here, '../../deploy/scenarios/swarm_chain.textproto'), '--out', join(dir, 'run'),
      '--domain', '26', '--wall-limit', '15']);
    const code = await run.ended;
    assert.ok(code === 0 || code === 1, `the run ends (exit ${code}):\n${run.output}`);
    replay = start(['replay', join(dir, 'run', 'recording.mcap'), '--listen', '127.0.0.1:0', '--paused']);
    const url = await until('the replay URL', () => urlIn(replay));
    const page = await ctx.newPage();
    const errors = [];
    page.on('pageerror', (e) => errors.push(e.message));
    await page.goto(url);
    let s = await until('the replay at its start', async () => {
      const v = await state(page);
      return v.replay && v.robots === 24 ? v : null;
    });
    assert.equal(s.replay.t, 0);
    assert.equal(s.replay.playing, false);
    // The page draws its bars four times a second.
    await page.waitForSelector('#replay-slider', { state: 'visible', timeout: 5000 });
    await page.waitForSelector('#pause', { state: 'hidden', timeout: 5000 });
    // Seek to three quarters with the slider: the view is that moment's.
    await page.evaluate(() => {
      const el = document.getElementById('replay-slider');
      el.value = '750';
      el.dispatchEvent(new Event('change'));
    });
    s = await until('the seek', async () => {
      const v = await state(page);
      return v.replay && Math.abs(v.replay.t - (v.replay.start + 0.75 * (v.replay.end - v.replay.start))) < 2 &&
        v.worldYield !== undefined ? v : null;
    });
    s = await until('the assembly at that moment', async () => {
      const v = await state(page);
      return v.assemblies > 0 && v.yield === v.worldYield ? v : null;
    });
    assert.ok(s.assemblies >= 1, 'sub-assemblies at that moment');
    await page.screenshot({ path: join(out, 'replay-seek.png') });
    // Back to the start: nothing built yet.
    await page.evaluate(() => window.flotilla.send({ op: 'seek', t: 0 }));
    s = await until('the seek back', async () => {
      const v = await state(page);
      return v.replay?.t < 1 ? v : null;
    });
    assert.equal(s.yield, 0);
    // A step: to the next rule event, paused there.
    await page.click('#replay-step');
    s = await until('a step', async () => {
      const v = await state(page);
      return v.replay?.t > 0 ? v : null;
    });
    assert.equal(s.replay.playing, false);
    // Play: time goes on.
    const before = s.replay.t;
    await page.click('#replay-play');
    s = await until('playing on', async () => {
      const v = await state(page);
      return v.replay?.playing && v.replay.t > before + 10 ? v : null;
    });
    assert.deepEqual(errors, []);
  } finally {
    await ctx.close();
    if (replay) { replay.kill('SIGTERM'); await replay.ended; }
  }

  // --publish: the replay on a DDS domain, seen by a live monitor there as a run.
  {
    const pub = start(['replay', join(dir, 'run', 'recording.mcap'), '--listen', '127.0.0.1:0', '--speed', '400',
      '--publish', '29']);
    await until('the publishing replay', () => urlIn(pub));
    const mon = spawn(bin.replace(/flotilla$/, 'flotilla-monitor'), ['--domain', '29', '--listen', '127.0.0.1:0'],
      { stdio: ['ignore', 'pipe', 'pipe'] });
    mon.output = '';
    mon.stdout.on('data', (d) => { mon.output += d; });
    const monEnded = new Promise((r) => mon.on('exit', r));
    const ctx2 = await browser();
    try {
      const page = await ctx2.newPage();
      await page.goto(await until('the live monitor', () => urlIn(mon)));
      const s = await until('the published run on the live monitor', async () => {
        const v = await state(page);
        return v.hello === 'well-mixed' && v.robots === 24 && v.assemblies > 0 ? v : null;
      }, 60000);
      assert.equal(s.replay, undefined, 'the live monitor sees a run, not a replay');
    } finally {
      await ctx2.close();
      mon.kill('SIGTERM');
      await monEnded;
      pub.kill('SIGTERM');
      await pub.ended;
    }
  }

  // Cut short: it says what it lost, and plays what is there.
  const whole = readFileSync(join(dir, 'run', 'recording.mcap'));
  const cut = join(dir, 'cut.mcap');
  writeFileSync(cut, whole.subarray(0, Math.floor(whole.length * 0.6)));
  const partial = start(['replay', cut, '--listen', '127.0.0.1:0', '--paused']);
  await until('the cut replay URL', () => urlIn(partial));
  assert.match(partial.output, /cut short/);
  assert.match(partial.output, /messages up to .* simulated are there/);
  partial.kill('SIGTERM');
  await partial.ended;
  assert.ok(statSync(cut).size > 0);
  rmSync(dir, { recursive: true, force: true });
});

// A run's interventions on its replay's page: listed with the faults as
// they come, marked on the yield plot, and the jump to the next fault
// stops at each (a virtual-time run of 8 processes with a delay step and a
// kill; its swarm on domain 26 too, after the test above).
test('a run\'s interventions are on its replay: listed, and next stops at each', { timeout: 300000 }, async () => {
  const dir = mkdtempSync('/tmp/flotilla-e2e-interventions-');
  const schedule = join(dir, 'schedule.textproto');
  writeFileSync(schedule, 'intervention { at_s: 100 robots: "0-3" link { delay: "const:3" } }\n' +
    'intervention { at_s: 150 robots: "5" kill: true }\n');
  const ctx = await browser();
  let replay;
  try {
    const run = start(['run', join(here, '../swarm/chain4_8.textproto'), '--out', join(dir, 'run'), '--domain', '26',
      '--virtual-time', '--link-delay', 'const:0.5', '--retry', '5', '--latch-timeout', '300', '--schedule', schedule]);
    const code = await run.ended;
    assert.equal(code, 0, `the run ends (exit ${code}):\n${run.output}`);
    replay = start(['replay', join(dir, 'run', 'recording.mcap'), '--listen', '127.0.0.1:0', '--paused']);
    const page = await ctx.newPage();
    const errors = [];
    page.on('pageerror', (e) => errors.push(e.message));
    await page.goto(await until('the replay URL', () => urlIn(replay)));
    await until('the replay at its start', async () => (await state(page)).robots === 8);
    const listed = () => page.evaluate(() =>
      Array.from(document.querySelectorAll('#faults li[data-kind="intervention"]')).map((li) => li.textContent));
    assert.deepEqual(await listed(), [], 'nothing yet at 0 s');
    await page.waitForSelector('#replay-fault', { state: 'visible', timeout: 5000 });
    for (const [t, text] of [[100, 'link of robots 0-3: delay const:3'], [150, 'kill robots 5']]) {
      await page.click('#replay-fault');
      const s = await until(`the jump to ${t} s`, async () => {
        const v = await state(page);
        return v.replay && Math.abs(v.replay.t - t) < 1 ? v : null;
      });
      assert.equal(s.replay.playing, false);
      const l = await until(`${text}, listed`, async () => {
        const now = await listed();
        return now.some((x) => x.includes(text)) ? now : null;
      });
      assert.ok(l.some((x) => x.startsWith(`t ${t}`)), `listed at its time: ${l}`);
    }
    assert.deepEqual(errors, []);
    await page.screenshot({ path: join(out, 'replay-interventions.png') });
  } finally {
    await ctx.close();
    if (replay) { replay.kill('SIGTERM'); await replay.ended; }
  }
  rmSync(dir, { recursive: true, force: true });
});
