// The dashboard end to end, in Debian's Chromium driven by playwright-core:
// a real 24-process tank swarm with its dashboard (robots drawn, the yield
// changing, a robot selected by a click, pause and resume of simulated
// time, a stop), and a monitor that joins a run already going. Run by
// ctest with FLOTILLA_BIN (the flotilla program) and FLOTILLA_E2E_OUT (where
// screenshots go); each swarm on its own DDS domain (tests/README.md).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { mkdirSync, mkdtempSync, rmSync, existsSync, readFileSync } from 'node:fs';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = dirname(fileURLToPath(import.meta.url));
const bin = process.env.FLOTILLA_BIN;
const out = process.env.FLOTILLA_E2E_OUT ?? join(here, 'output');
assert.ok(bin && existsSync(bin), `FLOTILLA_BIN (${bin}) must name the flotilla program`);
mkdirSync(out, { recursive: true });

async function browser() {
  return chromium.launchPersistentContext(mkdtempSync('/tmp/flotilla-chromium-'), {
    executablePath: '/usr/bin/chromium',
    headless: true,
    viewport: { width: 1400, height: 900 },
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
}

// Starts a program; resolves `lines` as it prints them.
function start(args, name) {
  const p = spawn(bin.replace(/flotilla$/, name ?? 'flotilla'), args, { stdio: ['ignore', 'pipe', 'pipe'] });
  p.output = '';
  p.stdout.on('data', (d) => { p.output += d; });
  p.stderr.on('data', (d) => { p.output += d; });
  p.ended = new Promise((resolve) => p.on('exit', (code, signal) => resolve({ code, signal })));
  return p;
}

// `said`: what to show if it never comes (a program's output).
async function until(what, f, ms = 60000, said = () => '') {
  const t0 = Date.now();
  for (;;) {
    const v = await f();
    if (v) return v;
    if (Date.now() - t0 > ms) throw new Error(`timed out waiting for ${what}\n${said()}`);
    await new Promise((r) => setTimeout(r, 100));
  }
}

const urlIn = (p) => p.output.match(/(http:\/\/127\.0\.0\.1:\d+\/\S*)/)?.[1];
const state = (page) => page.evaluate(() => {
  const f = window.flotilla, r = f.state.robots;
  let posed = 0, seen = 0;
  for (let i = 0; i < r.count; i++) { if (r.flags[i] & 8) posed++; if (r.flags[i] & 1) seen++; }
  return { connected: f.connected, robots: r.count, posed, seen, run: f.state.run, hello: f.state.hello?.world,
    x: Array.from(r.x.slice(0, 5)), selected: f.selected, assemblies: f.state.assemblies.list.length,
    yieldPoints: f.state.yield.length };
});

test('a live tank swarm: robots drawn, the yield changes, select, pause, resume, stop', { timeout: 300000 }, async () => {
  const dir = mkdtempSync('/tmp/flotilla-e2e-tank-');
  const run = start(['run', join(here, 'tank_dimers.textproto'), '--out', join(dir, 'run'), '--domain', '52',
    '--dashboard=0', '--wall-limit', '200']);
  const ctx = await browser();
  try {
    const url = await until('the dashboard URL', () => urlIn(run), 30000);
    const page = await ctx.newPage();
    const errors = [];
    page.on('pageerror', (e) => errors.push(e.message));
    await page.goto(url);
    // Every robot drawn at its pose, the run running.
    let s = await until('24 robots with poses', async () => {
      const v = await state(page);
      return v.posed === 24 && v.run?.state === 'running' && v.hello === 'tank' ? v : null;
    });
    assert.equal(s.robots, 24);
    const arrows = await page.evaluate(() => window.flotilla.state.hello.flow?.arrows.length ?? 0);
    assert.ok(arrows > 100, `the flow field comes with the run (${arrows} arrows)`);
    await page.check('#flow-toggle');
    // The yield changes.
    s = await until('the yield to rise', async () => {
      const v = await state(page);
      return v.run?.yield >= 1 ? v : null;
    }, 120000);
    assert.ok(s.yieldPoints >= 2, 'the yield plot has a step');
    // Pause: simulated time stands still for everyone, the bodies too.
    await page.click('#pause');
    await until('the run paused', async () => {
      const v = await state(page);
      return v.run?.state === 'paused' ? v : null;
    }, 10000);
    // Poses and statuses are separate topics: a pose written just before
    // the pause can reach the page after the status that says paused.
    await page.waitForTimeout(1000);
    const paused = await state(page);
    await page.waitForTimeout(2500);
    const still = await state(page);
    assert.equal(still.run.state, 'paused');
    assert.equal(still.run.t, paused.run.t, 'simulated time stood still while paused');
    assert.deepEqual(still.x, paused.x, 'the bodies stood still while paused');
    // A click on a robot selects it, in the view and in the table (robots
    // stand still while paused; at 10x they cross the tank in a second).
    const [x, y] = await page.evaluate(() => window.flotilla.view.screenPos(window.flotilla.state, 5));
    const box = await page.locator('#view').boundingBox();
    await page.mouse.click(box.x + x, box.y + y);
    s = await until('robot 5 selected', async () => {
      const v = await state(page);
      return v.selected === 5 ? v : null;
    }, 5000);
    await until('its row first in the table', () => page.evaluate(() =>
      document.querySelector('#robot-table tbody tr')?.dataset.robot === '5' &&
      document.querySelector('#robot-table tbody tr').className === 'selected'), 5000);
    // An intervention from the page: robot 5's sub-assembly (the click
    // filled it in) takes a 1 s link; the world carries it out and lists it.
    const robots = await until('the robots of robot 5\'s sub-assembly', async () => {
      const v = await page.inputValue('#iv-robots');
      return /(^|[,-])5([,-]|$)|^\d+-\d+$/.test(v) ? v : null;
    }, 5000);
    await page.selectOption('#iv-action', 'link');
    await page.fill('#iv-delay', 'const:1');
    await page.click('#iv-apply');
    const listed = await until('the intervention listed', () => page.evaluate(() =>
      Array.from(document.querySelectorAll('#faults li[data-kind="intervention"]')).map((li) => li.textContent)
        .find((t) => t.includes('delay const:1'))), 15000);
    assert.ok(listed.includes(`link of robots ${robots}`), `${listed} names ${robots}`);
    // A request that cannot hold is refused, and said.
    await page.fill('#iv-robots', '99');
    await page.click('#iv-apply');
    await until('the refusal said', () => page.evaluate(() =>
      /robot 99 is not in the swarm/.test(document.getElementById('iv-note').textContent)), 10000);
    await page.screenshot({ path: join(out, 'dashboard-paused.png') });
    // Resume: time goes on from where it stood.
    await page.click('#resume');
    const resumed = await until('the run running again', async () => {
      const v = await state(page);
      return v.run?.state === 'running' && v.run.t > still.run.t ? v : null;
    }, 10000);
    assert.ok(resumed.run.t > still.run.t);
    await page.waitForTimeout(1500);
    await page.screenshot({ path: join(out, 'dashboard.png') });
    // Paused again, so that the swarm (all its dimers in about 150 s
    // simulated) cannot finish before the page stops it: a new factor, then
    // stop from the page.
    await page.click('#pause');
    await until('the run paused again', async () => (await state(page)).run?.state === 'paused', 10000);
    await page.fill('#rtf-input', '25');
    await page.click('#rtf-set');
    await until('the factor at 25', async () => (await state(page)).run?.rtf === 25, 10000);
    page.on('dialog', (d) => d.accept());
    await page.click('#stop');
    const end = await run.ended;
    assert.equal(end.code, 3, `the run ends stopped by request (exit 3); output:\n${run.output}`);
    assert.deepEqual(errors, [], 'no page errors');
    // The page's intervention is in the run's history and report, and in its recording.
    const world = JSON.parse(readFileSync(join(dir, 'run', 'world.json'), 'utf8'));
    assert.equal(world.interventions.length, 1, JSON.stringify(world.interventions));
    assert.match(world.interventions[0].what, /^link of robots .*: delay const:1$/);
    const mcap = readFileSync(join(dir, 'run', 'recording.mcap'));
    assert.ok(mcap.includes(Buffer.from('/flotilla/intervention')), 'the recording has the intervention channel');
  } finally {
    await ctx.close();
    run.kill('SIGTERM');
    await run.ended;
    rmSync(dir, { recursive: true, force: true });
  }
});

// Robots whose processes left after the run's end, as the page counts them.
const ending = (page) => page.evaluate(() => {
  const f = window.flotilla, r = f.state.robots;
  let ended = 0, lost = 0;
  for (let i = 0; i < r.count; i++) { if (r.flags[i] & 32) ended++; if (r.flags[i] & 2) lost++; }
  const rows = Array.from(document.querySelectorAll('#robot-table tbody tr td:last-child')).map((td) => td.textContent);
  const faults = Array.from(document.querySelectorAll('#faults li')).map((li) => li.dataset.kind);
  return { ended, lost, rows, faults, run: f.state.run, conn: document.getElementById('conn').textContent,
    badge: document.getElementById('run-state').textContent, yieldText: document.getElementById('yield').textContent,
    lastYield: f.state.yield.at(-1), assemblies: f.state.assemblies.list.length };
});

test('a page kept open through the run\'s end shows how it ended, and so does its replay', { timeout: 300000 }, async () => {
  const dir = mkdtempSync('/tmp/flotilla-e2e-end-');
  const runDir = join(dir, 'run');
  // The page is open before the run starts (a monitor that waits on the
  // domain), so that it sees the whole run, however soon it ends: eight
  // robots, chains of four, built in seconds at 200x.
  const mon = start(['--domain', '43', '--listen', '127.0.0.1:0'], 'flotilla-monitor');
  const ctx = await browser();
  let replay, run;
  try {
    const url = await until('the monitor URL', () => urlIn(mon), 30000, () => mon.output);
    const page = await ctx.newPage();
    const errors = [];
    page.on('pageerror', (e) => errors.push(e.message));
    await page.goto(url);
    await until('the page to say it waits', () => page.evaluate(() =>
      window.flotilla?.connected && window.flotilla.state.run?.state === 'no run'), 15000);
    run = start(['run', join(here, '../swarm/chain4_8.textproto'), '--out', runDir, '--domain', '43',
      '--rtf', '200', '--wall-limit', '120']);
    const end = await run.ended;
    assert.equal(end.code, 0, `the run reaches its target (exit 0):\n${run.output}`);
    // The run is over and its robots' processes gone: the page keeps the end.
    let s = await until('the page to show the run ended', async () => {
      const v = await ending(page);
      return v.ended === 8 && v.run?.state === 'stopped' ? v : null;
    }, 30000, () => run.output);
    assert.equal(s.run.state, 'stopped');
    assert.match(s.badge, /stopped: target yield reached/);
    assert.equal(s.run.yield, 2, 'the final yield stands');
    assert.equal(s.yieldText, '2 / 2');
    assert.equal(s.lastYield[1], 2, 'the yield plot ends at the final yield');
    assert.equal(s.assemblies, 2, 'both chains stand');
    assert.equal(s.lost, 0, 'no robot lost');
    assert.equal(s.run.counts.lost, 0);
    assert.equal(s.run.counts.bonds_formed - s.run.counts.bonds_broken, 6, 'the chains\' six bonds stand');
    assert.ok(s.rows.every((r) => r === 'ended'), `every robot ended: ${s.rows}`);
    assert.ok(!s.faults.includes('robot_lost'), `no robot_lost fault: ${s.faults}`);
    // Its monitor gone too, the page says the run has ended and stops trying.
    mon.kill('SIGTERM');
    await mon.ended;
    s = await until('the page to say the run has ended', async () => {
      const v = await ending(page);
      return v.conn === 'the run has ended' ? v : null;
    }, 15000);
    assert.equal(s.ended, 8, 'what the page shows stands');
    await page.waitForTimeout(1500);
    assert.equal((await ending(page)).conn, 'the run has ended', 'the page stopped trying to reconnect');
    await page.screenshot({ path: join(out, 'dashboard-ended.png') });
    // Its replay, from the run folder, ends the same way.
    replay = start(['replay', runDir, '--listen', '127.0.0.1:0', '--paused']);
    const rurl = await until('the replay URL', () => urlIn(replay), 30000, () => replay.output);
    const rpage = await ctx.newPage();
    await rpage.goto(rurl);
    // The header is redrawn four times a second: its badge follows the state.
    const start0 = await until('the replay paused at the start', async () => {
      const v = await ending(rpage);
      return v.run?.replay && v.badge.startsWith('replay') ? v : null;
    }, 30000);
    assert.match(start0.badge, /^replay paused$/, `a paused replay says so: ${start0.badge}`);
    const endAt = start0.run.replay.end;
    await rpage.evaluate((t) => window.flotilla.send({ op: 'seek', t }), endAt);
    let seen;
    const r = await until('the replay at the end', async () => {
      const v = seen = await ending(rpage);
      return v.run?.replay?.t >= endAt - 1e-6 && v.ended === 8 && v.badge.includes('at the end') ? v : null;
    }, 30000, () => `end ${endAt}, the page: t ${seen?.run?.replay?.t}, ${seen?.ended} ended, badge "${seen?.badge}"` +
      `\n${run.output}`);
    assert.equal(r.run.yield, 2);
    assert.equal(r.assemblies, 2);
    assert.equal(r.lost, 0);
    assert.match(r.badge, /replay at the end · stopped: target yield reached/);
    // Nothing ahead: the jump to the next fault says so.
    await rpage.click('#replay-fault');
    await until('no fault ahead, said', () => rpage.evaluate(() =>
      /no fault after/.test(document.getElementById('replay-time').textContent)), 10000);
    assert.deepEqual(errors, [], 'no page errors');
  } finally {
    await ctx.close();
    mon.kill('SIGTERM');
    await mon.ended;
    if (run) { run.kill('SIGTERM'); await run.ended; }
    if (replay) { replay.kill('SIGTERM'); await replay.ended; }
    rmSync(dir, { recursive: true, force: true });
  }
});

test('a monitor started after the run began catches up, and its end changes nothing', { timeout: 300000 }, async () => {
  const dir = mkdtempSync('/tmp/flotilla-e2e-late-');
  const runDir = join(dir, 'run');
  // The monitor joins a run that has sub-assemblies and goes on well after:
  // the chain of six at 20x links at its first contacts (a progress line
  // every 10 s of wall time, 200 simulated seconds, says so), and none of
  // 1,000 runs at the agent level had its four chains within 500 s (25 s of
  // wall time here). A first chain is not asked for: 1.5 % of those runs had
  // none by 2,200 s (trapped in pieces that only an unlink frees).
  const run = start(['run', join(here, '../../deploy/scenarios/swarm_chain.textproto'), '--out', runDir,
    '--domain', '53', '--rtf', '20', '--wall-limit', '45']);
  const ctx = await browser();
  try {
    await until('links in the run', () => {
      if (run.exitCode !== null) throw new Error(`the run ended before it linked:\n${run.output}`);
      return /links [1-9]/.test(run.output);
    }, 120000, () => run.output);
    const mon = start([runDir, '--listen', '127.0.0.1:0'], 'flotilla-monitor');
    const url = await until('the monitor URL', () => urlIn(mon), 30000);
    const page = await ctx.newPage();
    await page.goto(url);
    // From the robots' latest statuses alone: every robot, every bond.
    const s = await until('the monitor to catch up', async () => {
      const v = await state(page);
      return v.seen === 24 && v.run?.state === 'running' && v.assemblies >= 1 && v.run.yield === v.run.world_yield
        ? v : null;
    }, 30000, () => run.output);
    assert.ok(s.assemblies >= 1, 'sub-assemblies rebuilt');
    assert.ok(s.run.monitor.joined_at > 0, 'it joined a run already going');
    await page.screenshot({ path: join(out, 'dashboard-late-join.png') });
    // Killed, the monitor leaves the run as it was.
    mon.kill('SIGKILL');
    await mon.ended;
    const end = await run.ended;
    assert.ok(end.code === 0 || end.code === 1, `the run ends as it would have (exit ${end.code}):\n${run.output}`);
    // At 20x a hop's wall milliseconds are simulated fiftieths of seconds, and
    // a monitor joining mid-run adds discovery traffic: the halves of a
    // transaction may lie further apart than check's default 10 s.
    const check = start(['check', '--max-disagreement', '120', join(runDir, 'history.pb')]);
    assert.equal((await check.ended).code, 0, `the history checks:\n${check.output}`);
  } finally {
    await ctx.close();
    run.kill('SIGTERM');
    await run.ended;
    rmSync(dir, { recursive: true, force: true });
  }
});

test('a monitor started before the run waits for it and learns it from the bus', { timeout: 300000 }, async () => {
  const dir = mkdtempSync('/tmp/flotilla-e2e-early-');
  const mon = start(['--domain', '54', '--listen', '127.0.0.1:0'], 'flotilla-monitor');
  const ctx = await browser();
  let run;
  try {
    const url = await until('the monitor URL', () => urlIn(mon), 30000);
    const page = await ctx.newPage();
    await page.goto(url);
    await until('the page to say it waits', () => page.evaluate(() =>
      window.flotilla.connected && window.flotilla.state.run?.state === 'no run'), 15000);
    run = start(['run', join(here, '../../deploy/scenarios/swarm_chain.textproto'), '--out', join(dir, 'run'),
      '--domain', '54', '--wall-limit', '20']);
    const s = await until('the run on the page', async () => {
      const v = await state(page);
      return v.hello === 'well-mixed' && v.seen === 24 && v.run?.state === 'running' ? v : null;
    }, 60000);
    assert.equal(s.robots, 24);
    // Learnt: the run has nothing more to show this test (SIGTERM stops it, exit 3).
    run.kill('SIGTERM');
    assert.equal((await run.ended).code, 3, `the run stops on SIGTERM (exit 3):\n${run.output}`);
  } finally {
    await ctx.close();
    mon.kill('SIGTERM');
    await mon.ended;
    if (run) { run.kill('SIGTERM'); await run.ended; }
    rmSync(dir, { recursive: true, force: true });
  }
});
