// Writes a ROS 2 bag in MCAP with the official libraries, as rosbag2's mcap
// storage plugin does: schema encoding "ros2msg" (the type's .msg text with
// its dependencies, the definitions of @foxglove/rosmsg-msgs-common), message
// encoding "cdr" (@foxglove/rosmsg2-serialization's MessageWriter), written
// by @mcap/core's McapWriter. The test fixtures of tests/ros2 are made here,
// never by tunnelslam's own writer.
// Usage: node make_bag.mjs NPM_PREFIX PLAN.json OUT.mcap
// PLAN: {"channels": [{"topic", "type", "definition"?, "encoding"?}],
//        "messages": FILE.jsonl (one {"topic", "log_time": "ns", "msg": {...}} a line),
//        "blob": FILE.bin (a uint8[] field {"blob": [offset, length]} is read from it),
//        "metadata": [{"name", "entries": {}}], "chunk_size": bytes}
import fs from "node:fs";
import { createRequire } from "node:module";
import path from "node:path";
import readline from "node:readline";

const [modules, planFile, outFile] = process.argv.slice(2);
const require = createRequire(path.join(path.resolve(modules), "node_modules", "resolve-from-here.js"));
const { McapWriter } = require("@mcap/core");
const { MessageWriter } = require("@foxglove/rosmsg2-serialization");
const { parse } = require("@foxglove/rosmsg");
const { ros2humble } = require("@foxglove/rosmsg-msgs-common");

const plan = JSON.parse(fs.readFileSync(planFile, "utf8"));
const planDir = path.dirname(planFile);
const blob = plan.blob ? fs.readFileSync(path.resolve(planDir, plan.blob)) : Buffer.alloc(0);

// "sensor_msgs/msg/PointCloud2" -> "sensor_msgs/PointCloud2", the table's keys.
const shortName = (type) => type.replace("/msg/", "/");

function fieldLine(f) {
  if (f.isConstant) return `${f.type} ${f.name}=${f.valueText ?? f.value}`;
  const array = f.isArray ? (f.arrayLength != undefined ? `[${f.arrayLength}]` : "[]") : "";
  return `${f.type}${array} ${f.name}`;
}

// The gendeps text of a type: its fields, then each dependency once after a
// line of '=' and "MSG: pkg/Type".
function definitionText(type) {
  const seen = new Set();
  const order = [];
  const visit = (name) => {
    const key = shortName(name);
    if (seen.has(key)) return;
    const def = ros2humble[key];
    if (!def) throw new Error(`no ROS 2 definition for ${name}`);
    seen.add(key);
    order.push(def);
    for (const f of def.definitions) if (f.isComplex) visit(f.type);
  };
  visit(type);
  return order
    .map((def, i) => (i === 0 ? "" : `${"=".repeat(80)}\nMSG: ${def.name}\n`) + def.definitions.map(fieldLine).join("\n"))
    .join("\n");
}

function withBlobs(value) {
  if (Array.isArray(value)) return value.map(withBlobs);
  if (value && typeof value === "object") {
    if (Array.isArray(value.blob)) return new Uint8Array(blob.buffer, blob.byteOffset + value.blob[0], value.blob[1]);
    return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, withBlobs(v)]));
  }
  return value;
}

class FileWritable {
  constructor(file) { this.fd = fs.openSync(file, "w"); this.at = 0n; }
  async write(buffer) { fs.writeSync(this.fd, buffer); this.at += BigInt(buffer.length); }
  position() { return this.at; }
  close() { fs.closeSync(this.fd); }
}

const writable = new FileWritable(outFile);
const writer = new McapWriter({ writable, chunkSize: plan.chunk_size ?? 1024 * 1024 });
await writer.start({ profile: "ros2", library: "tunnelslam tests/ros2/make_bag.mjs (@mcap/core)" });
const channels = new Map();
for (const c of plan.channels) {
  const text = c.definition ?? definitionText(c.type);
  const schemaId = await writer.registerSchema({ name: c.type, encoding: "ros2msg", data: new TextEncoder().encode(text) });
  const channelId = await writer.registerChannel({
    topic: c.topic, schemaId, messageEncoding: c.encoding ?? "cdr", metadata: new Map(),
  });
  channels.set(c.topic, { id: channelId, writer: new MessageWriter(parse(text, { ros2: true })), sequence: 0 });
}
for (const m of plan.metadata ?? []) await writer.addMetadata({ name: m.name, metadata: new Map(Object.entries(m.entries)) });

const lines = readline.createInterface({ input: fs.createReadStream(path.resolve(planDir, plan.messages)) });
let count = 0;
for await (const line of lines) {
  if (!line) continue;
  const m = JSON.parse(line);
  const channel = channels.get(m.topic);
  if (!channel) throw new Error(`message on ${m.topic}: no such channel in the plan`);
  const data = m.raw_b64 ? Buffer.from(m.raw_b64, "base64") : channel.writer.writeMessage(withBlobs(m.msg));
  const time = BigInt(m.log_time);
  await writer.addMessage({ channelId: channel.id, sequence: channel.sequence++, logTime: time, publishTime: time, data });
  ++count;
}
await writer.end();
writable.close();
console.log(`make-bag: ok: ${count} messages on ${channels.size} channels -> ${outFile}`);
