// Clients that misbehave, for tests/integration/live_test.sh: each connects to the live view
// during a mission and does one wrong thing. Writes what the server answered (--out):
//   garbage      (ws, with the protocol) text that is not JSON, JSON without "op", an unknown op,
//                subscriptions to a channel that does not exist and of the wrong shape, a binary
//                frame: answered each by a status message; then a 100 KB message: closed (1009)
//   no_protocol  (ws, without the foxglove.websocket.v1 subprotocol): refused at the handshake
//   cut_frame    (raw TCP) the upgrade, then a text frame that announces 1000 bytes and sends
//                10, then the socket is destroyed
//   cut_request  (raw TCP) half an HTTP upgrade request, then destroyed
//   node bad_clients.mjs HOST PORT --out FILE
import WebSocket from "ws";
import net from "node:net";
import fs from "node:fs";

const [host, port] = [process.argv[2], Number(process.argv[3])];
const out = process.argv[process.argv.indexOf("--out") + 1];
const url = `ws://${host}:${port}`;
const result = {};
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function garbage() {
  const r = { statuses: [], close_code: null };
  const ws = new WebSocket(url, ["foxglove.websocket.v1"]);
  ws.on("message", (data, binary) => {
    if (binary) return;
    const m = JSON.parse(data.toString());
    if (m.op === "status") r.statuses.push(m);
  });
  const closed = new Promise((res) => ws.on("close", (code) => { r.close_code = code; res(); }));
  await new Promise((res, rej) => { ws.on("open", res); ws.on("error", rej); });
  for (const text of ["not json{", '{"no": "op"}', '["op"]', '{"op": "fly"}',
                      '{"op": "subscribe", "subscriptions": [{"id": 1, "channelId": 99999}]}',
                      '{"op": "subscribe", "subscriptions": "all"}',
                      '{"op": "subscribe", "subscriptions": [{"id": -1, "channelId": "x"}]}',
                      '{"op": "unsubscribe", "subscriptionIds": 7}']) {
    ws.send(text);
    await sleep(50);
  }
  ws.send(Buffer.from([1, 2, 3, 4]), { binary: true });
  await sleep(300);
  r.statuses_before_oversized = r.statuses.length;
  ws.send("x".repeat(100 * 1024));
  await Promise.race([closed, sleep(5000)]);
  return r;
}

async function noProtocol() {
  const r = { opened: false, error: null };
  const ws = new WebSocket(url);
  await new Promise((res) => {
    ws.on("open", () => { r.opened = true; ws.close(); res(); });
    ws.on("error", (e) => { r.error = e.message; res(); });
    ws.on("unexpected-response", (req, resp) => { r.error = `HTTP ${resp.statusCode}`; res(); });
  });
  return r;
}

function raw(steps) {
  return new Promise((res) => {
    const r = { upgraded: false, error: null };
    const s = net.connect(port, host);
    s.on("error", (e) => { r.error = e.message; res(r); });
    s.on("connect", () => steps(s, r, () => { s.destroy(); res(r); }));
  });
}

async function cutFrame() {
  return raw((s, r, end) => {
    s.write(`GET / HTTP/1.1\r\nHost: ${host}:${port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n` +
            `Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n` +
            `Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n`);
    s.once("data", (d) => {
      r.upgraded = d.toString().startsWith("HTTP/1.1 101");
      // FIN + text, masked, 16-bit length 1000; then 10 of the 1000 bytes.
      const header = Buffer.from([0x81, 0x80 | 126, 0x03, 0xe8, 1, 2, 3, 4]);
      s.write(Buffer.concat([header, Buffer.alloc(10, 0x41)]));
      setTimeout(end, 200);
    });
  });
}

async function cutRequest() {
  return raw((s, r, end) => {
    s.write(`GET / HTTP/1.1\r\nHost: ${host}:${port}\r\nUpgrade: webs`);
    setTimeout(end, 200);
  });
}

for (const [name, f] of [["garbage", garbage], ["no_protocol", noProtocol], ["cut_frame", cutFrame], ["cut_request", cutRequest]]) {
  try {
    result[name] = await f();
  } catch (e) {
    result[name] = { error: String(e) };
  }
}
fs.writeFileSync(out, JSON.stringify(result, null, 1));
