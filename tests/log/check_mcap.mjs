// Reads a tunnelslam field log with the official MCAP TypeScript library
// (@mcap/core, decompression from @mcap/support) and compares it with the
// manifest the C++ test wrote; every message is decoded from its channel's
// embedded schema alone (JSON Schema, or ros2msg + CDR through
// @foxglove/rosmsg and @foxglove/rosmsg2-serialization, as Foxglove does),
// and our ros2msg definitions are checked against the published ROS 2 ones
// (@foxglove/rosmsg-msgs-common). Prints "mcap-check: ok" or every mismatch.
// Usage: node check_mcap.mjs NPM_PREFIX FILE.mcap MANIFEST.json
import fs from "node:fs";
import { createRequire } from "node:module";
import path from "node:path";

const [modules, file, manifestFile] = process.argv.slice(2);
const require = createRequire(path.join(path.resolve(modules), "node_modules", "resolve-from-here.js"));
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const { loadDecompressHandlers } = require("@mcap/support");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");
const { ros2humble } = require("@foxglove/rosmsg-msgs-common");

const bytes = new Uint8Array(fs.readFileSync(file));
const manifest = JSON.parse(fs.readFileSync(manifestFile, "utf8"));
const decompressHandlers = await loadDecompressHandlers();
const problems = [];
const expect = (what, got, want) => {
  if (String(got) !== String(want)) problems.push(`${what}: got ${got}, expected ${want}`);
};

// Indexed reading: footer, summary, chunk indexes, statistics.
const readable = {
  size: async () => BigInt(bytes.length),
  read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
};
const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
expect("profile", reader.header.profile, manifest.profile);
expect("channels", reader.channelsById.size, manifest.channels.length);
expect("schemas", reader.schemasById.size, manifest.channels.length);
expect("chunks", reader.chunkIndexes.length, reader.statistics.chunkCount);
expect("statistics.messageCount", reader.statistics.messageCount, manifest.messages.length);
expect("statistics.messageStartTime", reader.statistics.messageStartTime, manifest.start_time);
expect("statistics.messageEndTime", reader.statistics.messageEndTime, manifest.end_time);
const topicOf = new Map();
const decoderOf = new Map();  // channel id -> (bytes) => decoded message

// A ros2msg schema's top-level fields as "type name" lines, for comparison.
const fieldsOf = (definitions) => definitions[0].definitions.filter((d) => !d.isConstant)
  .map((d) => `${d.type}${d.isArray ? `[${d.arrayLength ?? ""}]` : ""} ${d.name}`).join("; ");
function schemaDecoder(topic, schema, encoding) {
  const text = new TextDecoder().decode(schema.data);
  if (schema.encoding === "jsonschema" && encoding === "json") {
    JSON.parse(text);
    return (bytes) => JSON.parse(new TextDecoder().decode(bytes));
  }
  if (schema.encoding === "ros2msg" && encoding === "cdr") {
    const definitions = parse(text, { ros2: true });
    const published = ros2humble[schema.name.replace("/msg/", "/")];
    if (published) {
      const ours = fieldsOf(definitions);
      const theirs = fieldsOf([published]);
      if (ours !== theirs) problems.push(`${topic}: ${schema.name} fields "${ours}", published "${theirs}"`);
    }
    const reader = new MessageReader(definitions);
    return (bytes) => reader.readMessage(bytes);
  }
  problems.push(`${topic}: schema encoding ${schema.encoding} / message encoding ${encoding} is not decodable`);
  return null;
}
// A decoded message's own stamp (header.stamp, or stamp), in ns, if it has one.
const stampOf = (msg) => {
  const t = msg?.header?.stamp ?? msg?.stamp;
  return t && t.sec !== undefined && t.nanosec !== undefined ? BigInt(t.sec) * 1000000000n + BigInt(t.nanosec) : null;
};
for (const want of manifest.channels) {
  const channel = [...reader.channelsById.values()].find((c) => c.topic === want.topic);
  if (!channel) { problems.push(`channel ${want.topic} missing`); continue; }
  topicOf.set(channel.id, want.topic);
  const schema = reader.schemasById.get(channel.schemaId);
  expect(`${want.topic} encoding`, channel.messageEncoding, want.message_encoding);
  expect(`${want.topic} schema name`, schema?.name, want.schema_name);
  expect(`${want.topic} schema encoding`, schema?.encoding, want.schema_encoding);
  expect(`${want.topic} count`, reader.statistics.channelMessageCounts.get(channel.id), want.count);
  try {
    const decode = schema && schemaDecoder(want.topic, schema, channel.messageEncoding);
    if (decode) decoderOf.set(channel.id, decode);
  } catch (e) { problems.push(`${want.topic} schema: ${e}`); }
}

// Every message's contents, in log-time order, chunk CRCs validated.
const key = (m) => `${m.log_time}|${m.topic}|${m.sequence}`;
const wanted = new Map(manifest.messages.map((m) => [key(m), m]));
let seen = 0;
let lastTime = -1n;
for await (const m of reader.readMessages({ validateCrcs: true })) {
  const got = { log_time: m.logTime, topic: topicOf.get(m.channelId), sequence: m.sequence };
  const want = wanted.get(key(got));
  if (m.logTime < lastTime) problems.push(`message at ${m.logTime} out of log-time order`);
  lastTime = m.logTime;
  if (!want) { problems.push(`unexpected message ${key(got)}`); continue; }
  expect(`${key(got)} publish_time`, m.publishTime, want.log_time);
  expect(`${key(got)} data`, Buffer.from(m.data).toString("base64"), want.data_b64);
  if (want.json !== undefined)
    expect(`${key(got)} json`, JSON.stringify(JSON.parse(Buffer.from(m.data))), JSON.stringify(JSON.parse(want.json)));
  const decode = decoderOf.get(m.channelId);
  if (decode) {
    try {
      const msg = decode(m.data);
      const stamp = stampOf(msg);
      if (stamp !== null && want.stamped) expect(`${key(got)} decoded stamp`, stamp, want.log_time);
      if (want.width !== undefined) expect(`${key(got)} decoded width`, msg.width ?? msg.rgb?.width, want.width);
    } catch (e) { problems.push(`${key(got)}: not decodable from its schema: ${e}`); }
  }
  ++seen;
}
expect("messages read", seen, manifest.messages.length);

// Streamed reading: every record of the file, data and summary sections.
const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
stream.append(bytes);
const counts = {};
for (let r; (r = stream.nextRecord()); ) counts[r.type] = (counts[r.type] ?? 0) + 1;
if (!stream.done()) problems.push("stream reader did not reach the end of the file");
const chunks = reader.statistics.chunkCount;
expect("Header records", counts.Header, 1);
expect("Footer records", counts.Footer, 1);
expect("DataEnd records", counts.DataEnd, 1);
expect("Statistics records", counts.Statistics, 1);
expect("ChunkIndex records", counts.ChunkIndex, chunks);
expect("Message records", counts.Message, manifest.messages.length);
expect("Schema records (data + summary)", counts.Schema, 2 * manifest.channels.length);
expect("Channel records (data + summary)", counts.Channel, 2 * manifest.channels.length);
expect("Metadata records", counts.Metadata, manifest.metadata_count);
if (!(counts.MessageIndex >= chunks)) problems.push(`MessageIndex records: ${counts.MessageIndex} < ${chunks}`);

if (problems.length) {
  console.log(problems.join("\n"));
  process.exit(1);
}
console.log(`mcap-check: ok (${seen} messages, ${chunks} chunks, ${manifest.channels.length} channels)`);
