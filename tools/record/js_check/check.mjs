// check.mjs: checks that an MCAP file written by vsearch's C++ recorder opens and decodes with the
// standard JavaScript libraries that Foxglove uses: @mcap/core (indexed and streaming readers; chunks
// with compression "zstd" are decompressed with @foxglove/wasm-zstd), @foxglove/omgidl-parser (the
// "omgidl" schemas) and @foxglove/omgidl-serialization (the "cdr" messages). Every message of every
// channel is decoded; per-channel counts are cross-checked against the file's Statistics record and
// between the two readers. Each decoded message is also re-encoded with the library's MessageWriter:
// the re-encoding must be as long as the payload, or shorter by at most 3 trailing pad bytes
// (otherwise the decode left bytes unread, or read past its layout); bytes that differ elsewhere
// (alignment padding written with non-zero content) are counted, not failed.
//
//   cd tools/record/js_check && npm install && node check.mjs FILE.mcap
//
// Prints a JSON summary on stdout and exits 0 when all is well; prints the failures (and the summary)
// on stderr and exits 1 otherwise. Channels without a schema (schema id 0) are reported as skipped.
import { open } from "node:fs/promises";
import { createReadStream } from "node:fs";
import process from "node:process";

import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import zstd from "@foxglove/wasm-zstd";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader, MessageWriter } from "@foxglove/omgidl-serialization";

const MAX_FAILURES_PER_TOPIC = 5;  // further ones are only counted
const MAX_ARRAY_IN_EXAMPLE = 8;    // longer arrays are shown as their length

// The readers' chunk decompressors, by MCAP compression string ("" needs none). zstd: the wasm module
// must have loaded (await zstd.isLoaded) before a chunk is read; the output must be exactly the
// chunk's uncompressed_size (wasm-zstd returns what the frames hold, up to that size).
const decompressHandlers = {
  zstd: (buffer, decompressedSize) => {
    const out = zstd.decompress(buffer, Number(decompressedSize));
    if (BigInt(out.byteLength) !== decompressedSize) {
      throw new Error(
        `zstd chunk data decompresses to ${out.byteLength} bytes, its uncompressed_size is ${decompressedSize}`);
    }
    return out;
  },
};

// IReadable over a fs.promises FileHandle, for McapIndexedReader.
class FileReadable {
  #handle;
  #size;
  constructor(handle, size) {
    this.#handle = handle;
    this.#size = size;
  }
  async size() {
    return this.#size;
  }
  async read(offset, length) {
    if (offset + length > this.#size) {
      throw new Error(`read of ${length} bytes at ${offset} past the end of the file (${this.#size} bytes)`);
    }
    const n = Number(length);
    const buffer = new Uint8Array(n);
    let done = 0;
    while (done < n) {
      const { bytesRead } = await this.#handle.read(buffer, done, n - done, Number(offset) + done);
      if (bytesRead === 0) throw new Error(`short read at ${Number(offset) + done}`);
      done += bytesRead;
    }
    return buffer;
  }
}

// A decoded message made printable: bigints as numbers (or strings when too large), typed and long
// arrays shortened to their length.
function printable(value) {
  if (typeof value === "bigint") {
    return value <= BigInt(Number.MAX_SAFE_INTEGER) && value >= -BigInt(Number.MAX_SAFE_INTEGER)
      ? Number(value)
      : value.toString();
  }
  if (ArrayBuffer.isView(value)) {
    if (value.length <= MAX_ARRAY_IN_EXAMPLE) return Array.from(value, printable);
    return `<${value.constructor.name} of length ${value.length}>`;
  }
  if (Array.isArray(value)) {
    if (value.length <= MAX_ARRAY_IN_EXAMPLE) return value.map(printable);
    return { length: value.length, first: printable(value[0]) };
  }
  if (value !== null && typeof value === "object") {
    const out = {};
    for (const [k, v] of Object.entries(value)) out[k] = printable(v);
    return out;
  }
  if (typeof value === "number" && !Number.isFinite(value)) return String(value);
  return value;
}

function errorText(e) {
  return e instanceof Error ? `${e.name}: ${e.message}` : String(e);
}

async function streamRead(path) {
  const reader = new McapStreamReader({ validateCrcs: true, decompressHandlers });
  const messagesByChannel = new Map();
  const recordsByType = {};
  let messages = 0;
  for await (const data of createReadStream(path, { highWaterMark: 1 << 20 })) {
    reader.append(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
    for (let record; (record = reader.nextRecord()); ) {
      recordsByType[record.type] = (recordsByType[record.type] ?? 0) + 1;
      if (record.type === "Message") {
        messages++;
        messagesByChannel.set(record.channelId, (messagesByChannel.get(record.channelId) ?? 0) + 1);
      }
    }
  }
  if (!reader.done()) {
    throw new Error(`stream ended before a complete MCAP file was parsed (${reader.bytesRemaining()} bytes unparsed)`);
  }
  return { messages, messagesByChannel, recordsByType };
}

async function main() {
  const path = process.argv[2];
  if (!path || process.argv.length !== 3) {
    process.stderr.write("usage: node check.mjs FILE.mcap\n");
    process.exit(2);
  }
  const failures = [];
  const fail = (what) => failures.push(what);
  const summary = { file: path, indexed_reader: "not run", stream_reader: "not run", topics: {} };
  await zstd.isLoaded;

  // 1. Streaming reader over all bytes.
  let stream;
  try {
    stream = await streamRead(path);
    summary.stream_reader = "ok";
    summary.stream_records = stream.recordsByType;
  } catch (e) {
    summary.stream_reader = "failed";
    fail(`McapStreamReader: ${errorText(e)}`);
  }

  // 2. Indexed reader.
  const handle = await open(path, "r");
  try {
    const size = BigInt((await handle.stat()).size);
    let reader;
    try {
      reader = await McapIndexedReader.Initialize({
        readable: new FileReadable(handle, size),
        decompressHandlers,
      });
      summary.indexed_reader = "ok";
    } catch (e) {
      summary.indexed_reader = "failed";
      fail(`McapIndexedReader.Initialize: ${errorText(e)}`);
    }
    if (reader) await checkIndexed(reader, stream, summary, fail);
  } finally {
    await handle.close();
  }

  summary.failures = failures.length;
  const { topics, ...rest } = summary;  // topics last
  const text = JSON.stringify({ ...rest, topics }, null, 2) + "\n";
  if (failures.length > 0) {
    process.stderr.write(text);
    process.stderr.write(`FAILED (${failures.length}):\n` + failures.map((f) => `  ${f}\n`).join(""));
    process.exit(1);
  }
  process.stdout.write(text);
}

async function checkIndexed(reader, stream, summary, fail) {
  summary.header = { profile: reader.header.profile, library: reader.header.library };
  summary.chunks = reader.chunkIndexes.length;
  summary.chunk_compression = {};  // compression string ("" shown as "none") -> chunks
  for (const ix of reader.chunkIndexes) {
    const key = ix.compression === "" ? "none" : ix.compression;
    summary.chunk_compression[key] = (summary.chunk_compression[key] ?? 0) + 1;
  }
  const stats = reader.statistics;
  if (!stats) fail("the file has no Statistics record in its summary section");
  else {
    summary.statistics = {
      messageCount: Number(stats.messageCount),
      schemaCount: stats.schemaCount,
      channelCount: stats.channelCount,
      chunkCount: stats.chunkCount,
      metadataCount: stats.metadataCount,
      attachmentCount: stats.attachmentCount,
      messageStartTime: stats.messageStartTime.toString(),
      messageEndTime: stats.messageEndTime.toString(),
    };
    if (stats.channelCount !== reader.channelsById.size) {
      fail(`Statistics.channelCount ${stats.channelCount} != ${reader.channelsById.size} channels in the summary`);
    }
    if (stats.schemaCount !== reader.schemasById.size) {
      fail(`Statistics.schemaCount ${stats.schemaCount} != ${reader.schemasById.size} schemas in the summary`);
    }
  }
  if (stream && stats && BigInt(stream.messages) !== stats.messageCount) {
    fail(`McapStreamReader saw ${stream.messages} messages, Statistics.messageCount is ${stats.messageCount}`);
  }

  // One MessageReader per channel (schemas parsed once each).
  const parsedBySchema = new Map();  // schema id -> {definitions} | {error}
  const channels = new Map();        // channel id -> state
  const keyOf = new Map();
  const topicUses = new Map();
  for (const ch of reader.channelsById.values()) topicUses.set(ch.topic, (topicUses.get(ch.topic) ?? 0) + 1);
  for (const ch of [...reader.channelsById.values()].sort((a, b) => a.id - b.id)) {
    const key = topicUses.get(ch.topic) > 1 ? `${ch.topic}#${ch.id}` : ch.topic;
    keyOf.set(ch.id, key);
    const st = {
      channel: ch, key, count: 0, failures: 0, example: undefined, messageReader: undefined, messageWriter: undefined,
      trailingPad: new Map(), reencodeDiffMessages: 0, reencodeDiffBytes: 0,
    };
    channels.set(ch.id, st);
    const entry = { channel_id: ch.id, message_encoding: ch.messageEncoding, count: 0 };
    summary.topics[key] = entry;
    if (ch.schemaId === 0) {
      st.skipped = true;
      entry.skipped = "no schema (schema id 0)";
      continue;
    }
    const schema = reader.schemasById.get(ch.schemaId);
    if (!schema) {
      fail(`${key}: schema id ${ch.schemaId} is not in the file`);
      continue;
    }
    entry.schema = schema.name;
    entry.schema_encoding = schema.encoding;
    if (schema.encoding !== "omgidl") {
      fail(`${key}: schema ${schema.name} has encoding "${schema.encoding}", expected "omgidl"`);
      continue;
    }
    if (ch.messageEncoding !== "cdr") {
      fail(`${key}: message encoding "${ch.messageEncoding}", expected "cdr"`);
      continue;
    }
    if (!parsedBySchema.has(schema.id)) {
      try {
        parsedBySchema.set(schema.id, { definitions: parseIDL(new TextDecoder().decode(schema.data)) });
      } catch (e) {
        parsedBySchema.set(schema.id, { error: errorText(e) });
        fail(`schema ${schema.name} (id ${schema.id}): parseIDL: ${errorText(e)}`);
      }
    }
    const parsed = parsedBySchema.get(schema.id);
    if (parsed.error) {
      entry.error = `parseIDL: ${parsed.error}`;
      continue;
    }
    try {
      st.messageReader = new MessageReader(schema.name, parsed.definitions);
      st.messageWriter = new MessageWriter(schema.name, parsed.definitions);
    } catch (e) {
      entry.error = `MessageReader: ${errorText(e)}`;
      fail(`${key}: new MessageReader("${schema.name}"): ${errorText(e)}`);
    }
  }

  // Decode every message.
  let total = 0;
  try {
    for await (const msg of reader.readMessages({ validateCrcs: true })) {
      total++;
      const st = channels.get(msg.channelId);
      if (!st) {
        fail(`message ${total - 1} (log time ${msg.logTime}) on channel ${msg.channelId}, which is not in the summary`);
        continue;
      }
      const index = st.count++;
      if (!st.messageReader) continue;  // skipped or already failed
      try {
        const decoded = st.messageReader.readMessage(msg.data);
        const again = st.messageWriter.writeMessage(decoded);
        const pad = msg.data.byteLength - again.byteLength;
        if (pad < 0 || pad > 3) {
          throw new Error(`re-encoding the decoded message gives ${again.byteLength} bytes, the payload has ` +
            `${msg.data.byteLength}: the decode ${pad > 0 ? "left bytes unread" : "read past its layout"}`);
        }
        st.trailingPad.set(pad, (st.trailingPad.get(pad) ?? 0) + 1);
        let differing = 0;
        for (let i = 0; i < again.byteLength; i++) if (again[i] !== msg.data[i]) differing++;
        for (let i = again.byteLength; i < msg.data.byteLength; i++) if (msg.data[i] !== 0) differing++;
        if (differing > 0) {
          st.reencodeDiffMessages++;
          st.reencodeDiffBytes += differing;
        }
        if (st.example === undefined) st.example = decoded;
      } catch (e) {
        if (st.failures++ < MAX_FAILURES_PER_TOPIC) {
          fail(`${st.key}: message ${index} (sequence ${msg.sequence}, log time ${msg.logTime}, ${msg.data.byteLength} bytes): ${errorText(e)}`);
        }
      }
    }
  } catch (e) {
    fail(`McapIndexedReader.readMessages: after ${total} messages: ${errorText(e)}`);
  }
  summary.messages_read = total;

  for (const st of channels.values()) {
    const entry = summary.topics[st.key];
    entry.count = st.count;
    if (st.messageReader) entry.decoded = st.count - st.failures;
    if (st.failures > MAX_FAILURES_PER_TOPIC) {
      fail(`${st.key}: ${st.failures - MAX_FAILURES_PER_TOPIC} more messages failed to decode`);
    }
    if (st.failures > 0) entry.decode_failures = st.failures;
    if (st.messageReader && st.count > 0) {
      entry.reencode = {
        trailing_pad_bytes: Object.fromEntries([...st.trailingPad].sort((a, b) => a[0] - b[0])),
        messages_with_nonzero_padding: st.reencodeDiffMessages,
        nonzero_padding_bytes: st.reencodeDiffBytes,
      };
    }
    if (stats) {
      const expected = stats.channelMessageCounts.get(st.channel.id);
      entry.statistics_count = expected === undefined ? 0 : Number(expected);
      if (BigInt(st.count) !== (expected ?? 0n)) {
        fail(`${st.key}: read ${st.count} messages, Statistics.channelMessageCounts says ${expected ?? "nothing (0)"}`);
      }
    }
    if (stream) {
      const streamed = stream.messagesByChannel.get(st.channel.id) ?? 0;
      entry.stream_count = streamed;
      if (streamed !== st.count) fail(`${st.key}: indexed reader read ${st.count} messages, stream reader ${streamed}`);
    }
    if (st.example !== undefined) entry.example = printable(st.example);
  }
  if (stats) {
    for (const id of stats.channelMessageCounts.keys()) {
      if (!channels.has(id)) fail(`Statistics counts messages for channel ${id}, which is not in the summary`);
    }
  }
  if (stream) {
    for (const id of stream.messagesByChannel.keys()) {
      if (!channels.has(id)) fail(`stream reader saw messages on channel ${id}, which is not in the summary`);
    }
  }
}

main().catch((e) => {
  process.stderr.write(`FAILED: ${e instanceof Error ? e.stack : String(e)}\n`);
  process.exit(1);
});
