// The dashboard: one WebSocket to the monitor (reconnecting), one state
// object, one draw loop. The page's state is open to tests and to the
// curious as window.flotilla (state, the view, stats, select()).

import { newState, applyRobotFrame, applyText, labelText } from './frames.js';
import { TankView } from './tank_view.js';
import { AssemblyView } from './assembly_view.js';
import { drawYield, drawHistogram, seconds } from './plots.js';
import { Tables } from './tables.js';
import { Controls, ReplayBar } from './controls.js';
import { Intervene } from './intervene.js';

const $ = (id) => document.getElementById(id);
const canvas = $('view');

const app = {
  state: newState(),
  connected: false,
  view: null,
  selected: -1,
  // Counters, and where the page's time goes (ms, summed): for benchmarks.
  stats: { paints: 0, paintFps: 0, latencyMs: [], monitorLagMs: [], frames: 0, bytes: 0, connects: 0, drawMs: 0, binaryMs: 0, textMs: 0, slowMs: 0 },
  clock: { offsetMs: null, rttMs: Infinity },  // the monitor's monotonic clock minus performance.now()
  send: () => {},
  select(i) { app.selected = i; if (app.view) app.view.selected = i; dirty = true; },
};
window.flotilla = app;

let dirty = true, lastPoseSerial = 0, socket = null, retry = 500;

const tables = new Tables((i) => app.select(i));
const controls = new Controls((m) => app.send(m));
const intervene = new Intervene((m) => app.send(m));
const replayBar = new ReplayBar((m) => app.send(m));

function setView() {
  const spatial = app.state.hello?.world === 'tank';
  const want = spatial ? TankView : AssemblyView;
  if (!(app.view instanceof want)) {
    app.view = new want(canvas);
    app.view.selected = app.selected;
    app.view.colourBy = $('colour-by').value;
    app.view.showFlow = $('flow-toggle').checked;
  }
  $('flow-toggle-label').hidden = !spatial || !app.state.hello?.flow;
}

function connect() {
  const token = new URLSearchParams(location.search).get('token');
  const url = `${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/ws${token ? `?token=${encodeURIComponent(token)}` : ''}`;
  const ws = new WebSocket(url);
  ws.binaryType = 'arraybuffer';
  socket = ws;
  setConn('connecting');
  ws.onopen = () => {
    app.connected = true; retry = 500; app.stats.connects++;
    setConn('connected');
    ping();
  };
  ws.onmessage = (e) => {
    const t0 = performance.now();
    if (typeof e.data === 'string') {
      const type = applyText(app.state, e.data);
      if (type === 'hello') { tables.reset(); setView(); }
      if (type === 'pong') onPong(JSON.parse(e.data));
      app.stats.textMs += performance.now() - t0;
    } else {
      applyRobotFrame(app.state, e.data);
      app.stats.binaryMs += performance.now() - t0;
    }
    app.stats.frames = app.state.frames;
    app.stats.bytes = app.state.bytes;
    dirty = true;
  };
  ws.onclose = () => {
    app.connected = false;
    // A run that has ended and whose monitor has gone will not come back:
    // the page keeps its last state and stops trying.
    if (app.state.run?.state === 'stopped' && !app.state.run?.replay) {
      app.ended = true;
      setConn('the run has ended');
      return;
    }
    setConn('disconnected');
    setTimeout(connect, retry);
    retry = Math.min(retry * 2, 5000);
  };
}

app.send = (m) => { if (socket?.readyState === WebSocket.OPEN) socket.send(JSON.stringify(m)); };

function ping() { app.send({ op: 'ping', t: performance.now() }); }
function onPong(m) {
  const now = performance.now(), rtt = now - m.t;
  // The probe with the shortest round trip gives the best offset.
  if (rtt <= app.clock.rttMs * 1.5 || app.clock.offsetMs === null) {
    app.clock.rttMs = Math.min(rtt, app.clock.rttMs * 1.1 + 0.05);
    app.clock.offsetMs = m.mono_ns / 1e6 - (m.t + now) / 2;
  }
}
setInterval(ping, 2000);

function setConn(s) { const b = $('conn'); b.dataset.state = s; b.textContent = s; }

// The run's state as the badge says it. A replay says whether it plays,
// then what the recorded run was doing at that moment.
function runState(r, st) {
  const why = st === 'waiting' ? ` for discovery (${r.discovered}/${r.expected} robots)` : st === 'stopped' && r.reason ? `: ${r.reason}` : '';
  if (!r?.replay) return st + why;
  if (st === 'stopped') return `replay at the end · ${st}${why}`;
  return `replay ${r.replay.playing ? 'playing' : 'paused'}` + (r.t > 0 && st !== 'running' ? ` · ${st}` : '');
}

// The yield against the run's stop target, and the most the robots alive
// allow where that is more (the terminal says it the same way).
function yieldText(r) {
  const target = r.world_max_yield || r.max_yield;
  return `${r.yield} / ${target}` + (r.max_yield > target ? ` (max ${r.max_yield})` : '');
}

function header() {
  const s = app.state, r = s.run;
  $('run-name').textContent = s.hello ? `${s.hello.name || 'run'} · ${s.hello.world} · run ${s.hello.run_id}` : '';
  const st = r?.state ?? 'no run';
  const badge = $('run-state');
  badge.dataset.state = r?.replay && st !== 'stopped' ? (r.replay.playing ? 'running' : 'paused') : st;
  badge.textContent = runState(r, st);
  // A replay's time is its timeline's position (the world's status is written a few times a second).
  const t = r?.replay ? r.replay.t : r?.t;
  $('sim-time').textContent = t !== undefined ? seconds(t) : '–';
  $('rtf').textContent = r?.rtf ? String(+r.rtf.toPrecision(4)) : '–';
  $('yield').textContent = r?.yield !== undefined ? yieldText(r) : '–';
  $('robots').textContent = r?.alive !== undefined ? `${r.alive} alive of ${r.expected}` : '–';
  const note = $('view-note');
  if (app.selected >= 0 && app.selected < s.robots.count) {
    const i = app.selected, R = s.robots;
    note.textContent = `robot ${i}: label ${labelText(R.labelA[i], R.labelN[i])}, sub-assembly ${R.assembly[i]}`;
  } else {
    note.textContent = s.hello ? 'click a robot to select it; wheel to zoom, drag to pan' : r?.monitor?.bus === 'waiting' || r?.state === 'no run' ? 'waiting for a run on the bus…' : '';
  }
}

function side() {
  const s = app.state;
  const marks = s.faults.filter((f) => f.kind === 'intervention').map((f) => f.t);
  drawYield($('yield-plot'), s.yield, s.run?.t ?? 0, s.run?.max_yield ?? 0, marks);
  const which = $('prop-clock').value === 'wall' ? 'propagation_wall' : 'propagation_sim';
  const h = s.tables?.[which];
  drawHistogram($('prop-plot'), h);
  const c = s.tables?.cascades;
  $('prop-note').textContent = h ? `${h.total} cascades: p50 ${seconds(h.p50)}, p99 ${seconds(h.p99)}, max ${seconds(h.max)}; ${c?.open ?? 0} travelling, ${c?.superseded ?? 0} cut short` : '';
  const hop = s.tables?.bus_hop;
  $('hop-note').textContent = hop?.total ? `${hop.total} reports: p50 ${seconds(hop.p50)}, p99 ${seconds(hop.p99)} (wall, as the robots report it)` : 'no reports yet';
}

function fitCanvas() {
  const d = window.devicePixelRatio || 1;
  const w = Math.round(canvas.clientWidth * d), h = Math.round(canvas.clientHeight * d);
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; dirty = true; }
}

let lastSlow = 0, paintsInSecond = 0, secondStart = performance.now();
function loop(now) {
  requestAnimationFrame(loop);
  fitCanvas();
  if (app.view && dirty) {
    const t0 = performance.now();
    app.view.draw(app.state);
    app.stats.drawMs += performance.now() - t0;
    app.stats.paints++;
    paintsInSecond++;
    if (app.state.poseSerial !== lastPoseSerial) {
      lastPoseSerial = app.state.poseSerial;
      if (app.clock.offsetMs !== null && app.state.poseStampNs > 0) {
        const lat = performance.now() + app.clock.offsetMs - app.state.poseStampNs / 1e6;
        app.stats.latencyMs.push(lat);
        // The part of it before the monitor made the scene (bus, world, monitor).
        app.stats.monitorLagMs.push((app.state.madeNs - app.state.poseStampNs) / 1e6);
        if (app.stats.latencyMs.length > 2000) { app.stats.latencyMs.shift(); app.stats.monitorLagMs.shift(); }
      }
    }
    dirty = false;
  }
  if (now - secondStart >= 1000) {
    app.stats.paintFps = paintsInSecond * 1000 / (now - secondStart);
    paintsInSecond = 0; secondStart = now;
  }
  if (now - lastSlow > 250) {
    lastSlow = now;
    const t0 = performance.now();
    header();
    side();
    tables.update(app.state, app.selected);
    controls.update(app.state, app.connected);
    intervene.fill(app.state, app.selected);
    intervene.update(app.state, app.connected);
    replayBar.update(app.state);
    app.stats.slowMs += performance.now() - t0;
  }
}

canvas.addEventListener('click', (e) => {
  if (!app.view || app.view.dragged) { if (app.view) app.view.dragged = false; return; }
  const i = app.view.robotAt(app.state, e.offsetX, e.offsetY);
  app.select(i);
});
$('colour-by').addEventListener('change', (e) => { if (app.view) app.view.colourBy = e.target.value; dirty = true; });
$('flow-toggle').addEventListener('change', (e) => { if (app.view) app.view.showFlow = e.target.checked; dirty = true; });
canvas.addEventListener('wheel', () => { dirty = true; });
canvas.addEventListener('mousemove', (e) => { if (e.buttons) dirty = true; });
canvas.addEventListener('dblclick', () => { dirty = true; });
window.addEventListener('resize', () => { dirty = true; });

setView();
connect();
requestAnimationFrame(loop);
