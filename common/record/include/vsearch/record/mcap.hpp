// MCAP files (https://mcap.dev/spec, format version 0): the writer the recorder uses and the
// checked reader the replayer uses. No DDS here: records carry opaque payloads (CDR for vsearch).
//
// Written layout: magic, Header, then Chunks (compression "" or "zstd", Options::compression) each
// followed by its Message Index records, Metadata records, Data End (with the data section's CRC-32),
// the summary section (Schema, Channel, Statistics, Chunk Index, Metadata Index groups), one Summary
// Offset per group, Footer (summary_start, summary_offset_start, summary_crc), magic. A zstd chunk
// holds one zstd frame of its records; its uncompressed_size and uncompressed_crc are those of the
// records, and Message Index offsets count into the uncompressed records (as the spec says).
//
//   record::McapWriter w("run.mcap", {});   // or Options with compression = "zstd"
//   auto s = w.add_schema("vsearch::msg::RobotState", "omgidl", idl_text);
//   auto c = w.add_channel(s, "robot/state", "cdr", {{"qos_profile", "state"}});
//   w.write({c, seq, log_ns, pub_ns, bytes});
//   w.close();
//   record::McapFile f = record::read_mcap("run.mcap");   // throws McapError(offset) if broken
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace vsearch::record {

// Anything wrong with an MCAP file: what, and the byte offset in the file where it broke.
class McapError : public std::runtime_error {
 public:
  McapError(const std::string& what, std::uint64_t offset);
  std::uint64_t offset() const { return offset_; }

 private:
  std::uint64_t offset_;
};

struct McapSchema {
  std::uint16_t id = 0;
  std::string name;      // e.g. "vsearch::msg::RobotState"
  std::string encoding;  // e.g. "omgidl"
  std::string data;      // e.g. the IDL text
};

struct McapChannel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;  // e.g. "cdr"
  std::map<std::string, std::string> metadata;
};

struct McapMessage {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;      // ns since the Unix epoch
  std::uint64_t publish_time = 0;  // ns since the Unix epoch
  std::vector<std::uint8_t> data;
};

struct McapMetadata {
  std::string name;
  std::map<std::string, std::string> entries;
};

struct McapStatistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

class McapWriter {
 public:
  struct Options {
    std::string profile = "";          // the Header's profile ("" = none; ros2 would be "ros2")
    std::string library = "vsearch";   // the Header's library
    std::size_t chunk_size = 1 << 20;  // a chunk is closed once its records reach this many bytes
    std::string compression = "";      // of every chunk: "" (none) or "zstd"
    int compression_level = 3;         // zstd's level (ZSTD_minCLevel() .. ZSTD_maxCLevel())
  };
  // Opens (truncates) path and writes magic + Header. Throws McapError(.., 0) when it cannot, and
  // std::invalid_argument (before touching path) for a compression other than "" or "zstd" or a
  // compression_level outside zstd's range.
  McapWriter(const std::string& path, const Options& options);
  // Closes if not yet closed (errors are swallowed: call close() to see them).
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // Ids start at 1 (schema id 0 means "no schema" in MCAP). Schema and Channel records are
  // written into the data section (in the current chunk) and again in the summary.
  std::uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata);
  // Throws std::invalid_argument for an unknown channel id. Messages need not come in log-time
  // order (chunk and statistics times are min / max).
  void write(const McapMessage& m);
  // A Metadata record (outside chunks) and its Metadata Index in the summary.
  void add_metadata(const McapMetadata& m);
  // Flushes the open chunk, writes Data End, summary, summary offsets, footer, magic; closes.
  // Idempotent. Throws McapError on an I/O error.
  void close();

  std::uint64_t message_count() const;
  std::uint64_t bytes_written() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A whole MCAP file, read and checked against the specification:
//  - magic at both ends, the Header first, every record's length inside the file, the Footer last;
//  - every record of a known opcode parses exactly (its fields fill its length; unknown opcodes
//    are skipped as the spec allows);
//  - chunks: compression "" or "zstd" (anything else is an error naming it, at the chunk's offset);
//    zstd data must decompress (libzstd) to exactly the declared uncompressed_size, which may not
//    exceed 256 MiB nor what its zstd bytes can hold (32768 per byte, + 128 KiB); uncompressed_size and uncompressed_crc (when not 0) match the records, records
//    inside parse, message index offsets point at Message records of that channel with that log
//    time. A fault inside a zstd chunk's records is reported at the Chunk record's offset (the
//    message names the offset within the uncompressed records);
//  - Data End's data_section_crc (when not 0) matches the bytes before it; summary_crc (when not 0);
//  - the summary: Summary Offsets point at groups of their opcode, Chunk Indexes at Chunk records
//    with the same times and sizes, Statistics counts equal what the data section holds;
//  - Messages refer to known channels, channels to known schemas (or 0).
// Throws McapError with the offset of the first byte of the record (or field) that is wrong.
struct McapFile {
  std::string profile, library;
  std::vector<McapSchema> schemas;    // in order of appearance (each id once)
  std::vector<McapChannel> channels;  // in order of appearance (each id once)
  std::vector<McapMessage> messages;  // in file order
  std::vector<McapMetadata> metadata;
  McapStatistics statistics;          // from the summary (checked against the data)
  std::uint64_t summary_start = 0, summary_offset_start = 0;
  std::size_t chunk_count = 0;
  // recover_mcap only: read without the summary, up to recovered_bytes; why it stopped there
  // (empty: the data section was whole up to its end).
  bool recovered = false;
  std::uint64_t recovered_bytes = 0;
  std::string recovery_note;

  const McapChannel* channel(std::uint16_t id) const;
  const McapSchema* schema(std::uint16_t id) const;
};
McapFile read_mcap(const std::string& path, bool recover = false);
McapFile parse_mcap(const std::uint8_t* bytes, std::size_t size);
// A file whose writer never finished it (killed): magic and Header must be whole, then every
// record of the data section up to the first one that is cut or broken, as `mcap recover` reads
// it; the summary is not needed (statistics counted from the messages read). Throws McapError
// only when the magic or the Header is bad.
McapFile recover_mcap(const std::uint8_t* bytes, std::size_t size);

}  // namespace vsearch::record
