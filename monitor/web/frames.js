// Decoding what the monitor sends (monitor/frames.h has the layout) into
// the page's one state object: robots as typed arrays, the rest as plain
// objects. Nothing here draws.

export const SEEN = 1, LOST = 2, BUSY = 4, HAS_POSE = 8, IN_TARGET = 16, ENDED = 32;

export function newState() {
  return {
    hello: null,          // the run: rules, target, world, tank, flow
    run: null,            // its state now (time, factor, counts, monitor)
    tables: null,         // rule firings, histograms, cascades
    assemblies: { free: 0, list: [] },
    yield: [],            // [t, yield] at every change
    faults: [],           // newest last, at most 500 kept
    robots: emptyRobots(0),
    poseStampNs: 0,       // the world's clock at the newest poses
    madeNs: 0,            // the monitor's clock when the newest frame was made
    poseSerial: 0,        // counts pose frames
    frames: 0, bytes: 0,
  };
}

function emptyRobots(n) {
  return {
    count: n,
    x: new Float32Array(n), y: new Float32Array(n), yaw: new Float32Array(n),
    labelA: new Uint32Array(n), labelN: new Uint8Array(n),
    latched: new Uint8Array(n), bonded: new Uint8Array(n), flags: new Uint8Array(n),
    assembly: new Uint32Array(n), committed: new Uint32Array(n), aborted: new Uint32Array(n),
  };
}

const HEADER = 48, POSE = 6, RECORD = 24;

// A binary robot frame. Returns false if it is malformed (then it is ignored).
export function applyRobotFrame(state, buf) {
  const v = new DataView(buf);
  if (buf.byteLength < HEADER || v.getUint8(0) !== 1) return false;
  const flags = v.getUint8(1);
  const n = v.getUint32(4, true), changed = v.getUint32(8, true);
  const hasPoses = (flags & 1) !== 0;
  let at = HEADER;
  const poseBytes = hasPoses ? n * POSE + ((n * POSE) % 4) : 0;
  if (buf.byteLength < HEADER + poseBytes + changed * RECORD) return false;
  if (state.robots.count !== n) state.robots = emptyRobots(n);
  const r = state.robots;
  state.madeNs = Number(v.getBigInt64(32, true));
  if (hasPoses) {
    const scale = v.getFloat64(40, true);
    for (let i = 0; i < n; i++, at += POSE) {
      r.x[i] = v.getInt16(at, true) * scale;
      r.y[i] = v.getInt16(at + 2, true) * scale;
      r.yaw[i] = v.getUint16(at + 4, true) / 65536 * 2 * Math.PI;
    }
    at = HEADER + poseBytes;
    state.poseStampNs = Number(v.getBigInt64(24, true));
    state.poseSerial++;
  }
  for (let k = 0; k < changed; k++, at += RECORD) {
    const i = v.getUint32(at, true);
    if (i >= n) continue;
    r.labelA[i] = v.getUint32(at + 4, true);
    r.labelN[i] = v.getUint8(at + 8);
    r.latched[i] = v.getUint8(at + 9);
    r.bonded[i] = v.getUint8(at + 10);
    r.flags[i] = v.getUint8(at + 11);
    r.assembly[i] = v.getUint32(at + 12, true);
    r.committed[i] = v.getUint32(at + 16, true);
    r.aborted[i] = v.getUint32(at + 20, true);
  }
  state.simT = v.getFloat64(16, true);
  state.frames++;
  state.bytes += buf.byteLength;
  return true;
}

const MAX_FAULTS = 500;

// A JSON text message: hello, state or pong. Returns its type.
export function applyText(state, text) {
  let m;
  try { m = JSON.parse(text); } catch { return null; }
  state.bytes += text.length;
  if (m.type === 'hello') {
    const fresh = newState();
    fresh.frames = state.frames;
    fresh.bytes = state.bytes;
    Object.assign(state, fresh);
    state.hello = m;
    return 'hello';
  }
  if (m.type !== 'state') return m.type ?? null;
  state.run = m.run;
  if (m.tables) state.tables = m.tables;
  if (m.assemblies) state.assemblies = m.assemblies;
  if (m.yield) {
    state.yield.length = Math.min(state.yield.length, m.yield.from);
    for (const p of m.yield.points) state.yield.push(p);
  }
  if (m.faults) {
    for (const f of m.faults.items) state.faults.push(f);
    if (state.faults.length > MAX_FAULTS) state.faults.splice(0, state.faults.length - MAX_FAULTS);
  }
  return 'state';
}

export function labelText(a, n) { return `${a}/${n}`; }

export function slotsText(mask, connectors) {
  const out = [];
  for (let k = 1; k <= connectors; k++) if (mask & (1 << (k - 1))) out.push(k);
  return out.join(',') || '–';
}
