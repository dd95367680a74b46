// The Foxglove WebSocket protocol with an independent client: npm's
// @foxglove/ws-protocol FoxgloveClient (over npm's ws) connects to the
// monitor of a live tank run and to a replay of its recording, is told of
// the channels with their Protobuf schemas, subscribes, and decodes the
// messages (protobufjs) as Foxglove would; both subprotocols are echoed.
// Run by ctest with FLOTILLA_BIN; its swarm on DDS domain 27.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { mkdtempSync, rmSync, existsSync } from 'node:fs';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import wsProtocol from '@foxglove/ws-protocol';
import WebSocket from 'ws';

const { FoxgloveClient } = wsProtocol;
import protobuf from 'protobufjs';
import descriptor from 'protobufjs/ext/descriptor/index.js';

const here = dirname(fileURLToPath(import.meta.url));
const bin = process.env.FLOTILLA_BIN;
assert.ok(bin && existsSync(bin), `FLOTILLA_BIN (${bin}) must name the flotilla program`);

function start(args) {
  const p = spawn(bin, args, { stdio: ['ignore', 'pipe', 'pipe'] });
  p.output = '';
  p.stdout.on('data', (d) => { p.output += d; });
  p.stderr.on('data', (d) => { p.output += d; });
  p.ended = new Promise((resolve) => p.on('exit', (code) => resolve(code)));
  return p;
}

async function until(what, f, ms = 60000) {
  const t0 = Date.now();
  for (;;) {
    const v = await f();
    if (v) return v;
    if (Date.now() - t0 > ms) throw new Error(`timed out waiting for ${what}`);
    await new Promise((r) => setTimeout(r, 100));
  }
}

const urlIn = (p) => p.output.match(/(http:\/\/127\.0\.0\.1:\d+\/)/)?.[1];

// Connects, subscribes to `topics`, and counts what decodes.
async function listen(httpUrl, topics, want, subprotocol = FoxgloveClient.SUPPORTED_SUBPROTOCOL) {
  const ws = new WebSocket(`${httpUrl.replace('http', 'ws')}foxglove`, [subprotocol]);
  const client = new FoxgloveClient({ ws });
  const got = { protocol: null, info: null, channels: [], decoded: {}, robots: new Set(), cubes: 0 };
  const types = new Map(), topicOf = new Map();
  ws.on('open', () => { got.protocol = ws.protocol; });
  client.on('serverInfo', (i) => { got.info = i; });
  client.on('advertise', (channels) => {
    for (const c of channels) {
      got.channels.push(c);
      assert.equal(c.encoding, 'protobuf');
      const set = descriptor.FileDescriptorSet.decode(Buffer.from(c.schema, 'base64'));
      types.set(c.id, protobuf.Root.fromDescriptor(set).lookupType(c.schemaName));
      if (topics.includes(c.topic)) topicOf.set(client.subscribe(c.id), c);
    }
  });
  client.on('message', ({ subscriptionId, data }) => {
    const c = topicOf.get(subscriptionId);
    const m = types.get(c.id).decode(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
    got.decoded[c.topic] = (got.decoded[c.topic] ?? 0) + 1;
    if (c.topic === '/flotilla/robot_status') got.robots.add(m.robot_id ?? m.robotId ?? 0);
    if (c.topic === '/tank/scene') got.cubes += m.entities.length;
  });
  await until('messages', () => topics.every((t) => (got.decoded[t] ?? 0) >= want));
  client.close();
  return got;
}

test('Foxglove clients see a live tank run and its replay', { timeout: 300000 }, async () => {
  const dir = mkdtempSync('/tmp/flotilla-e2e-foxglove-');
  let run, replay;
  try {
    run = start(['run', join(here, 'tank_dimers.textproto'), '--out', join(dir, 'run'), '--domain', '27',
      '--dashboard=0', '--wall-limit', '40']);
    const url = await until('the dashboard URL', () => urlIn(run));
    const live = await listen(url, ['/flotilla/robot_status', '/tank/scene', '/flotilla/world_status'], 20);
    assert.equal(live.protocol, 'foxglove.websocket.v1');
    assert.equal(live.info.name, 'flotilla');
    assert.ok(live.channels.some((c) => c.topic === '/tank/scene' && c.schemaName === 'foxglove.SceneUpdate'));
    assert.ok(live.robots.size > 1 && live.cubes > 0);
    // The SDK's subprotocol works the same, and is echoed.
    const sdk = await listen(url, ['/flotilla/world_status'], 2, 'foxglove.sdk.v1');
    assert.equal(sdk.protocol, 'foxglove.sdk.v1');
    // Every channel advertised carries messages, the clock and the latches too.
    const all = live.channels.map((c) => c.topic);
    await listen(url, all, 1);
    await run.ended;

    replay = start(['replay', join(dir, 'run', 'recording.mcap'), '--listen', '127.0.0.1:0', '--speed', '20']);
    const rurl = await until('the replay URL', () => urlIn(replay));
    const again = await listen(rurl, ['/flotilla/robot_status', '/tank/scene'], 10);
    assert.ok(again.robots.size > 1 && again.cubes > 0, 'the replay plays into Foxglove as if live');
    // What the replay advertises it sends: the recorded clock and latch states too.
    const every = await listen(rurl, again.channels.map((c) => c.topic), 1);
    assert.ok(every.decoded['/flotilla/clock'] >= 1 && every.decoded['/flotilla/latch_state'] >= 1,
      `every advertised channel plays: ${JSON.stringify(every.decoded)}`);
  } finally {
    if (run) { run.kill('SIGTERM'); await run.ended; }
    if (replay) { replay.kill('SIGTERM'); await replay.ended; }
    rmSync(dir, { recursive: true, force: true });
  }
});
