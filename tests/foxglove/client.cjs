// The Foxglove WebSocket protocol's own client (@foxglove/ws-protocol), driven by
// tests/foxglove.rs against a running graph. Every mode prints JSON lines on stdout.
//
//   node client.cjs watch URL COUNT TOPIC...   subscribe, decode COUNT messages of each topic
//                                             (TOPIC@N: N of that one) with the advertised
//                                             schemas (protobufjs for protobuf, JSON.parse for
//                                             json)
//   node client.cjs churn URL ROUNDS TOPIC     two clients connect, take 3 messages of TOPIC
//                                             each and leave, ROUNDS times; the bridge's RSS
//                                             from /gazeflow/health after each round
//   node client.cjs bad URL TOPIC              a garbage handshake, a subscription to a channel
//                                             that does not exist, a client that stops reading;
//                                             then a good client must still get frames
//   node client.cjs latency URL SECS TOPIC     for SECS seconds: per message, arrival (wall
//                                             clock) minus the gazeflow header's publish time;
//                                             one line with the count, gaps and percentiles
//                                             (`gazeflow bench foxglove` runs this)

"use strict";
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");
const protobuf = require("protobufjs");
const descriptor = require("protobufjs/ext/descriptor");
const net = require("net");

const SUBPROTOCOL = "foxglove.sdk.v1";
const HEADER_FIELD = 1000; // gazeflow's header rides in this unknown protobuf field

function out(v) {
  process.stdout.write(JSON.stringify(v) + "\n");
}

// Resolves once the server accepts TCP connections (it starts as its node joins the graph).
async function portOpen(url, tries = 100) {
  const { hostname, port } = new URL(url);
  for (let i = 0; i < tries; i++) {
    const ok = await new Promise((resolve) => {
      const s = net.connect(Number(port), hostname, () => { s.destroy(); resolve(true); });
      s.on("error", () => resolve(false));
    });
    if (ok) return;
    await new Promise((r) => setTimeout(r, 100));
  }
  throw new Error(`${url}: nothing listens`);
}

function connect(url) {
  const client = new FoxgloveClient({ ws: new WebSocket(url, [SUBPROTOCOL]) });
  const channels = new Promise((resolve, reject) => {
    client.on("advertise", resolve);
    client.on("error", reject);
  });
  return { client, channels };
}

function decoderFor(channel) {
  if (channel.encoding === "json") {
    return (bytes) => JSON.parse(Buffer.from(bytes).toString("utf8"));
  }
  if (channel.encoding !== "protobuf" || channel.schemaEncoding !== "protobuf") {
    throw new Error(`${channel.topic}: unexpected encoding ${channel.encoding}`);
  }
  const fds = descriptor.FileDescriptorSet.decode(Buffer.from(channel.schema, "base64"));
  const type = protobuf.Root.fromDescriptor(fds).lookupType(channel.schemaName);
  return (bytes) => {
    const msg = type.toObject(type.decode(bytes), { longs: String, bytes: Buffer });
    msg.gazeflow_header = unknownField(bytes, HEADER_FIELD);
    return msg;
  };
}

// The bytes of length-delimited field `number`, read with protobufjs's own wire reader.
function unknownField(bytes, number) {
  const r = protobuf.Reader.create(bytes);
  while (r.pos < r.len) {
    const tag = r.uint32();
    if (tag >>> 3 === number && (tag & 7) === 2) {
      return Buffer.from(r.bytes()).toString("base64");
    }
    r.skipType(tag & 7);
  }
  return null;
}

function summary(topic, schemaName, m, logTime) {
  const s = { topic, schema: schemaName, log_time_ns: logTime.toString() };
  if (m.timestamp) {
    s.stamp_ns = (BigInt(m.timestamp.seconds ?? m.timestamp.sec ?? 0) * 1000000000n +
      BigInt(m.timestamp.nanos ?? m.timestamp.nsec ?? 0)).toString();
  }
  if (schemaName === "foxglove.RawImage") {
    Object.assign(s, { width: m.width, height: m.height, encoding: m.encoding, step: m.step,
      data_len: m.data ? m.data.length : 0 });
  } else if (schemaName === "foxglove.CompressedImage") {
    Object.assign(s, { format: m.format, data_len: m.data ? m.data.length : 0 });
  } else if (schemaName === "foxglove.ImageAnnotations") {
    s.circles = (m.circles || []).length;
    s.points = (m.points || []).length;
    s.positions = (m.circles || []).map((c) => [c.position.x, c.position.y]);
  } else {
    s.json = m;
  }
  s.gazeflow_header = m.gazeflow_header ?? null;
  return s;
}

async function watch(url, count, topics) {
  await portOpen(url);
  const { client, channels } = connect(url);
  const advertised = await channels;
  out({ channels: advertised.map((c) => ({ topic: c.topic, schema: c.schemaName,
    encoding: c.encoding })) });
  const bySub = new Map();
  const left = new Map();
  for (const spec of topics) {
    const [topic, n] = spec.includes("@") ? spec.split("@") : [spec, count];
    const ch = advertised.find((c) => c.topic === topic);
    if (!ch) throw new Error(`no channel ${topic}`);
    bySub.set(client.subscribe(ch.id), { ch, decode: decoderFor(ch) });
    left.set(topic, Number(n));
  }
  await new Promise((resolve, reject) => {
    client.on("close", () => reject(new Error(`closed with ${JSON.stringify([...left])} left`)));
    client.on("message", ({ subscriptionId, timestamp, data }) => {
      const sub = bySub.get(subscriptionId);
      if (!sub || left.get(sub.ch.topic) <= 0) return;
      const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
      out(summary(sub.ch.topic, sub.ch.schemaName, sub.decode(bytes), timestamp));
      left.set(sub.ch.topic, left.get(sub.ch.topic) - 1);
      if ([...left.values()].every((n) => n <= 0)) resolve();
    });
  });
  client.close();
}

async function takeFrom(url, topic, n) {
  const { client, channels } = connect(url);
  const ch = (await channels).find((c) => c.topic === topic);
  if (!ch) throw new Error(`no channel ${topic}`);
  const decode = decoderFor(ch);
  let last = null;
  let got = 0;
  await new Promise((resolve, reject) => {
    client.on("close", () => reject(new Error(`${topic}: closed after ${got} messages`)));
    client.subscribe(ch.id);
    client.on("message", ({ data }) => {
      last = decode(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
      if (++got >= n) resolve();
    });
  });
  client.close();
  return last;
}

async function churn(url, rounds, topic) {
  await portOpen(url);
  for (let round = 0; round < rounds; round++) {
    await Promise.all([takeFrom(url, topic, 3), takeFrom(url, topic, 3)]);
    const health = await takeFrom(url, "/gazeflow/health", 1);
    out({ round, rss_kb: health.bridge.rss_kb, clients: health.bridge.clients });
  }
}

function garbageHandshake(port) {
  return new Promise((resolve) => {
    const s = net.connect(port, "127.0.0.1", () => s.write("HELLO gazeflow\r\n\r\n"));
    let answer = "";
    s.on("data", (d) => { answer += d.toString("latin1"); });
    s.on("close", () => resolve(answer.split("\r\n")[0]));
    s.on("error", () => resolve(answer.split("\r\n")[0]));
    setTimeout(() => { s.destroy(); resolve("no answer in 5 s"); }, 5000);
  });
}

function wsFrame(text) {
  const payload = Buffer.from(text, "utf8");
  if (payload.length > 125) throw new Error("frame too long for this helper");
  const mask = Buffer.from([1, 2, 3, 4]);
  const masked = Buffer.from(payload.map((b, i) => b ^ mask[i % 4]));
  return Buffer.concat([Buffer.from([0x81, 0x80 | payload.length]), mask, masked]);
}

// A client that completes the handshake, subscribes to `channelId`, and then never reads.
function stalledClient(port, channelId) {
  return new Promise((resolve, reject) => {
    const s = net.connect(port, "127.0.0.1", () => {
      s.write(["GET / HTTP/1.1", `Host: 127.0.0.1:${port}`, "Upgrade: websocket",
        "Connection: Upgrade", "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==",
        "Sec-WebSocket-Version: 13", `Sec-WebSocket-Protocol: ${SUBPROTOCOL}`, "", ""]
        .join("\r\n"));
    });
    s.once("data", (d) => {
      if (!d.toString("latin1").startsWith("HTTP/1.1 101")) {
        reject(new Error("stalled client: no upgrade"));
        return;
      }
      s.write(wsFrame(JSON.stringify({ op: "subscribe",
        subscriptions: [{ id: 1, channelId }] })));
      s.pause();
      resolve(s);
    });
    s.on("error", () => {});
  });
}

async function bad(url, topic) {
  await portOpen(url);
  const port = Number(new URL(url).port);
  out({ garbage_handshake: await garbageHandshake(port) });

  const { client, channels } = connect(url);
  const ch = (await channels).find((c) => c.topic === topic);
  const statuses = [];
  client.on("status", (s) => statuses.push(s));
  client.subscribe(987654321);
  await new Promise((r) => setTimeout(r, 1000));
  out({ unknown_channel_status: statuses.map((s) => s.message) });
  client.close();

  const stalled = await stalledClient(port, ch.id);
  await new Promise((r) => setTimeout(r, 3000));
  const start = Date.now();
  const frame = await takeFrom(url, topic, 10);
  out({ good_client_after_stall_ms: Date.now() - start, width: frame.width });
  stalled.destroy();
}

// The wall clock in ns, sub-millisecond (Date.now() has 1 ms steps).
function nowNs() {
  return BigInt(Math.round((performance.timeOrigin + performance.now()) * 1000)) * 1000n;
}

async function latency(url, secs, topic) {
  await portOpen(url);
  const { client, channels } = connect(url);
  const ch = (await channels).find((c) => c.topic === topic);
  if (!ch) throw new Error(`no channel ${topic}`);
  const lat = [];
  let first = null, last = null, gaps = 0, bytes = 0;
  client.subscribe(ch.id);
  client.on("message", ({ data }) => {
    const arrival = nowNs();
    const bytesIn = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    const head = unknownField(bytesIn, HEADER_FIELD);
    if (head === null) return;
    const h = Buffer.from(head, "base64");
    const seq = h.readBigUInt64LE(8);
    const published = h.readBigUInt64LE(24);
    if (last !== null && seq > last + 1n) gaps += Number(seq - last - 1n);
    if (first === null) first = seq;
    last = seq;
    bytes += bytesIn.length;
    lat.push(Number(arrival - published) / 1000);
  });
  await new Promise((r) => setTimeout(r, secs * 1000));
  client.close();
  lat.sort((a, b) => a - b);
  const q = (p) => (lat.length ? lat[Math.min(lat.length - 1, Math.round((lat.length - 1) * p))] : 0);
  out({ received: lat.length, skipped: gaps, bytes, p50_us: q(0.5), p99_us: q(0.99),
    max_us: lat.length ? lat[lat.length - 1] : 0 });
}

async function main() {
  const [mode, url, ...rest] = process.argv.slice(2);
  if (mode === "watch") await watch(url, Number(rest[0]), rest.slice(1));
  else if (mode === "churn") await churn(url, Number(rest[0]), rest[1]);
  else if (mode === "bad") await bad(url, rest[0]);
  else if (mode === "latency") await latency(url, Number(rest[0]), rest[1]);
  else throw new Error(`unknown mode ${mode}`);
  process.exit(0);
}

main().catch((e) => {
  process.stderr.write(`client: ${e.stack || e}\n`);
  process.exit(1);
});
