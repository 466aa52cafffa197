// The live view's test client (tests/integration/live_test.sh): Foxglove's own protocol client
// (@foxglove/ws-protocol) connects to a running `vsearch ... --live PORT`, subscribes to every
// channel it is told of, and decodes every message as the Foxglove app does: CDR with the
// channel's omgidl schema (@foxglove/omgidl-parser + omgidl-serialization), JSON with
// JSON.parse. Writes what it saw as JSON (--out): the channels, messages and decode failures
// per channel, the progress values decoded from mission/progress and /vsearch/progress, and a
// sample of each derived message's shape.
//   node client.mjs ws://localhost:PORT --out FILE [--seconds N] [--until-final]
import ws_protocol from "@foxglove/ws-protocol";
import omgidl_parser from "@foxglove/omgidl-parser";
import omgidl_serialization from "@foxglove/omgidl-serialization";
import WebSocket from "ws";
import fs from "node:fs";

const { FoxgloveClient } = ws_protocol;
const { parseIDL } = omgidl_parser;
const { MessageReader } = omgidl_serialization;
const url = process.argv[2];
const arg = (name, dflt) => {
  const i = process.argv.indexOf(name);
  return i > 0 ? process.argv[i + 1] : dflt;
};
const out = arg("--out", "client.json");
const seconds = Number(arg("--seconds", "120"));
const untilFinal = process.argv.includes("--until-final");

const client = new FoxgloveClient({ ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
const channels = new Map();  // id -> channel
const bySub = new Map();     // subscription id -> {channel, reader}
const readers = new Map();   // schema name -> MessageReader
const seen = {};             // topic -> {encoding, schemaName, messages, failures, first_error}
const progress = { "mission/progress": [], "/vsearch/progress": [] };
const shapes = {};
let serverInfo = null;
const statuses = [];
let done = false;

function reader(ch) {
  if (ch.encoding !== "cdr") return null;
  if (!readers.has(ch.schemaName)) readers.set(ch.schemaName, new MessageReader(ch.schemaName, parseIDL(ch.schema)));
  return readers.get(ch.schemaName);
}

function finish(why) {
  if (done) return;
  done = true;
  const report = {
    why, url, serverInfo, statuses,
    channels: [...channels.values()].map((c) => ({ id: c.id, topic: c.topic, encoding: c.encoding, schemaName: c.schemaName, schemaEncoding: c.schemaEncoding })),
    seen, progress, shapes,
  };
  fs.writeFileSync(out, JSON.stringify(report, (k, v) => (typeof v === "bigint" ? Number(v) : v), 1));
  client.close();
  process.exit(0);
}

client.on("serverInfo", (i) => { serverInfo = i; });
client.on("status", (s) => statuses.push(s));
client.on("error", (e) => statuses.push({ level: 2, message: "client error: " + e.message }));
client.on("close", () => finish("closed by the server"));
client.on("advertise", (list) => {
  for (const ch of list) {
    channels.set(ch.id, ch);
    let r = null;
    try {
      r = reader(ch);
    } catch (e) {
      seen[ch.topic] = { encoding: ch.encoding, schemaName: ch.schemaName, messages: 0, failures: 0, schema_error: String(e) };
    }
    bySub.set(client.subscribe(ch.id), { ch, r });
  }
});
client.on("message", ({ subscriptionId, data }) => {
  const s = bySub.get(subscriptionId);
  if (!s) return;
  const t = s.ch.topic;
  const e = (seen[t] ??= { encoding: s.ch.encoding, schemaName: s.ch.schemaName, messages: 0, failures: 0 });
  e.messages++;
  let m;
  try {
    m = s.ch.encoding === "cdr" ? s.r.readMessage(data) : JSON.parse(new TextDecoder().decode(data));
  } catch (err) {
    e.failures++;
    e.first_error ??= String(err);
    return;
  }
  if (t === "mission/progress" || t === "/vsearch/progress")
    progress[t].push({ view: Number(m.view), unknown_percent: m.unknown_percent, state: m.state });
  if (t.startsWith("/vsearch/") && !shapes[t]) {
    const shape = {};
    for (const [k, v] of Object.entries(m)) shape[k] = Array.isArray(v) ? `array(${v.length})` : typeof v === "object" ? "object" : v;
    if (m.data) shape.data_bytes = Buffer.from(m.data, "base64").length;
    shapes[t] = shape;
  }
  if (t === "/vsearch/scene" && m.entities) shapes["/vsearch/scene"].entity_ids = m.entities.map((x) => x.id);
  if (untilFinal && t === "mission/progress" && m.state !== "running") setTimeout(() => finish("the mission's final progress"), 1000);
});
setTimeout(() => finish("timeout"), seconds * 1000);
