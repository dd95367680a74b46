// A run's recording read by independent readers: npm's @mcap/core (the
// indexed reader, through the summary and message indexes, and the
// streaming reader, record by record), zstd by @foxglove/wasm-zstd, and
// every payload decoded by protobufjs with the schema the channel
// advertises. Run by ctest with FLOTILLA_BIN; its swarm on DDS domain 24.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync, existsSync } from 'node:fs';
import { open } from 'node:fs/promises';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { McapIndexedReader, McapStreamReader } from '@mcap/core';
import zstd from '@foxglove/wasm-zstd';
import protobuf from 'protobufjs';
import descriptor from 'protobufjs/ext/descriptor/index.js';

const here = dirname(fileURLToPath(import.meta.url));
const bin = process.env.FLOTILLA_BIN;
assert.ok(bin && existsSync(bin), `FLOTILLA_BIN (${bin}) must name the flotilla program`);

function run(args) {
  return new Promise((resolve) => {
    const p = spawn(bin, args, { stdio: ['ignore', 'pipe', 'pipe'] });
    let output = '';
    p.stdout.on('data', (d) => { output += d; });
    p.stderr.on('data', (d) => { output += d; });
    p.on('exit', (code) => resolve({ code, output }));
  });
}

const decompressHandlers = {
  zstd: (buffer, size) => zstd.decompress(buffer, Number(size)),
};

// A channel's schema (a FileDescriptorSet) as a protobufjs type.
function typeOf(schema) {
  const set = descriptor.FileDescriptorSet.decode(schema.data);
  return protobuf.Root.fromDescriptor(set).lookupType(schema.name);
}

test('a tank run\'s recording reads in @mcap/core, as the run counted it, and decodes', { timeout: 300000 }, async () => {
  await zstd.isLoaded;
  const dir = mkdtempSync('/tmp/flotilla-e2e-rec-');
  try {
    const r = await run(['run', join(here, 'tank_dimers.textproto'), '--out', join(dir, 'run'), '--domain', '24',
      '--rtf', '20', '--target-yield', '4', '--wall-limit', '60']);
    assert.ok(r.code === 0 || r.code === 1, `the run ends (exit ${r.code}):\n${r.output}`);
    const summary = JSON.parse(readFileSync(join(dir, 'run', 'summary.json'), 'utf8'));
    const counted = summary.recording.messages;
    assert.equal(summary.recording.complete, true);
    for (const topic of ['/flotilla/run', '/flotilla/robot_status', '/flotilla/rule_event', '/flotilla/pose',
      '/flotilla/world_status', '/flotilla/clock', '/flotilla/latch_state', '/flotilla/snapshot', '/tank/scene']) {
      assert.ok(counted[topic] > 0, `${topic} recorded (${JSON.stringify(counted)})`);
    }

    // The indexed reader: summary, channels, schemas, statistics.
    const file = await open(join(dir, 'run', 'recording.mcap'), 'r');
    const readable = {
      size: async () => BigInt((await file.stat()).size),
      read: async (offset, size) => {
        const buf = Buffer.alloc(Number(size));
        await file.read(buf, 0, Number(size), Number(offset));
        return buf;
      },
    };
    const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
    const byTopic = new Map([...reader.channelsById.values()].map((c) => [c.topic, c]));
    assert.deepEqual([...byTopic.keys()].sort(), Object.keys(counted).sort());
    for (const [id, n] of reader.statistics.channelMessageCounts) {
      assert.equal(Number(n), counted[reader.channelsById.get(id).topic], `statistics of ${reader.channelsById.get(id).topic}`);
    }
    const types = new Map();
    for (const c of reader.channelsById.values()) {
      const schema = reader.schemasById.get(c.schemaId);
      assert.equal(c.messageEncoding, 'protobuf');
      assert.equal(schema.encoding, 'protobuf');
      types.set(c.id, typeOf(schema));
    }
    assert.equal(reader.schemasById.get(byTopic.get('/tank/scene').schemaId).name, 'foxglove.SceneUpdate');
    // Every message through the index, decoded with its channel's schema.
    const seen = {};
    let robots = 0, cubes = 0, plans = 0, lastTime = -1n;
    for await (const m of reader.readMessages({ validateCrcs: true })) {
      const topic = reader.channelsById.get(m.channelId).topic;
      seen[topic] = (seen[topic] ?? 0) + 1;
      assert.ok(m.logTime >= lastTime, 'messages in log-time order');
      lastTime = m.logTime;
      const msg = types.get(m.channelId).decode(m.data);
      if (topic === '/flotilla/robot_status') { assert.ok((msg.robot_id ?? msg.robotId) < 24); robots++; }
      if (topic === '/tank/scene') cubes += msg.entities.reduce((k, e) => k + e.cubes.length, 0);
      if (topic === '/flotilla/run') { assert.equal(msg.modules, 24); plans++; }
    }
    assert.deepEqual(seen, counted, 'every message read back through the index');
    assert.ok(robots > 24 && cubes >= 24 && plans === 1);
    // A span of time through the index.
    const mid = (reader.statistics.messageStartTime + reader.statistics.messageEndTime) / 2n;
    let spanned = 0;
    for await (const m of reader.readMessages({ startTime: mid, endTime: mid + 5_000_000_000n, topics: ['/flotilla/pose'] })) {
      assert.ok(m.logTime >= mid && m.logTime <= mid + 5_000_000_000n);
      spanned++;
    }
    assert.ok(spanned > 0, 'poses in a 5 s span');
    await file.close();

    // The streaming reader, record by record, agrees.
    const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
    stream.append(readFileSync(join(dir, 'run', 'recording.mcap')));
    let streamed = 0, footer = false;
    for (let rec; (rec = stream.nextRecord()); ) {
      if (rec.type === 'Message') streamed++;
      if (rec.type === 'Footer') footer = true;
    }
    assert.ok(footer && stream.done());
    assert.equal(streamed, Object.values(counted).reduce((a, b) => a + b, 0));

    // flotilla check reads the recording's rule events as a history.
    const check = await run(['check', join(dir, 'run', 'recording.mcap')]);
    assert.equal(check.code, 0, check.output);
  } finally {
    rmSync(dir, { recursive: true, force: true });
  }
});
