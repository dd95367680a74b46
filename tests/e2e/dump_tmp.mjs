import { McapStreamReader } from '@mcap/core';
import { readFileSync } from 'node:fs';
import zstd from '@foxglove/wasm-zstd';
import protobuf from 'protobufjs';
import descriptor from 'protobufjs/ext/descriptor/index.js';
await zstd.isLoaded;
const buf = readFileSync(process.argv[2]);
const robot = Number(process.argv[3]);
const r = new McapStreamReader({ decompressHandlers: { zstd: (d, n) => zstd.decompress(d, Number(n)) } });
r.append(buf);
const ch = {}, schemas = {}, types = {};
let rec;
const counts = {};
while ((rec = r.nextRecord())) {
  if (rec.type === 'Schema') schemas[rec.id] = rec;
  if (rec.type === 'Channel') { ch[rec.id] = rec.topic; const s = schemas[rec.schemaId]; types[rec.id] = protobuf.Root.fromDescriptor(descriptor.FileDescriptorSet.decode(s.data)).lookupType(s.name); }
  if (rec.type === 'Message') {
    const t = ch[rec.channelId];
    if (t === '/flotilla/snapshot' || t === '/flotilla/clock') continue;
    const m = types[rec.channelId].toObject(types[rec.channelId].decode(rec.data), {longs: Number});
    const s = JSON.stringify(m);
    const sim = Number(rec.logTime) / 1e9;
    if (t === '/flotilla/rule_event' || (t==='/flotilla/latch_state' && (m.robot===robot||m.peer===robot) && sim > 1000 && sim < 3000) || (t === '/flotilla/robot_status' && m.robotId === robot && sim>1000 && sim < 1300)) console.log(sim.toFixed(2), t, s);
    if (t==='/flotilla/world_status' && sim > 1000 && sim < 1400) console.log(sim.toFixed(2), t, s);
  }
}
