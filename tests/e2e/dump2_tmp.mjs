import { McapStreamReader } from '@mcap/core';
import { readFileSync } from 'node:fs';
import zstd from '@foxglove/wasm-zstd';
import protobuf from 'protobufjs';
import descriptor from 'protobufjs/ext/descriptor/index.js';
await zstd.isLoaded;
const buf = readFileSync(process.argv[2]);
const r = new McapStreamReader({ decompressHandlers: { zstd: (d, n) => zstd.decompress(d, Number(n)) } });
r.append(buf);
const ch = {}, schemas = {}, types = {};
let rec, last, lastStatus = {};
while ((rec = r.nextRecord())) {
  if (rec.type === 'Schema') schemas[rec.id] = rec;
  if (rec.type === 'Channel') { ch[rec.id] = rec.topic; const s = schemas[rec.schemaId]; types[rec.id] = protobuf.Root.fromDescriptor(descriptor.FileDescriptorSet.decode(s.data)).lookupType(s.name); }
  if (rec.type === 'Message') {
    const t = ch[rec.channelId];
    if (t === '/flotilla/snapshot') last = types[rec.channelId].toObject(types[rec.channelId].decode(rec.data), {longs: Number});
    if (t === '/flotilla/robot_status') { const m = types[rec.channelId].toObject(types[rec.channelId].decode(rec.data), {longs: Number}); lastStatus[m.robotId] = m; }
  }
}
for (const m of last.robot) console.log(JSON.stringify(m));

