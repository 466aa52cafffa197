// MCAP files, format version 0 (see mcap.hpp): the chunked writer and the checked reader.
#include "vsearch/record/mcap.hpp"

#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <utility>

namespace vsearch::record {

McapError::McapError(const std::string& what, std::uint64_t offset)
    : std::runtime_error(what + " at offset " + std::to_string(offset)), offset_(offset) {}

const McapChannel* McapFile::channel(std::uint16_t id) const {
  for (const auto& c : channels) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

const McapSchema* McapFile::schema(std::uint16_t id) const {
  for (const auto& s : schemas) {
    if (s.id == id) return &s;
  }
  return nullptr;
}

namespace {

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
constexpr std::uint64_t kRecordHead = 9;  // opcode u8 + content length u64

enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

std::uint32_t crc32_of(const std::uint8_t* p, std::uint64_t n, std::uint32_t crc = 0) {
  uLong c = crc;
  while (n > 0) {
    const uInt piece = static_cast<uInt>(std::min<std::uint64_t>(n, 1u << 30));
    c = ::crc32(c, p, piece);
    p += piece;
    n -= piece;
  }
  return static_cast<std::uint32_t>(c);
}

std::string hex_op(std::uint8_t op) {
  static const char* digits = "0123456789abcdef";
  std::string s = "0x";
  s += digits[op >> 4];
  s += digits[op & 15];
  return s;
}

std::string op_name(std::uint8_t op) {
  static const char* names[] = {
      "",         "Header",         "Footer",         "Schema",     "Channel",          "Message",
      "Chunk",    "Message Index",  "Chunk Index",    "Attachment", "Attachment Index", "Statistics",
      "Metadata", "Metadata Index", "Summary Offset", "Data End"};
  if (op >= 1 && op <= 0x0F) return std::string(names[op]) + " (" + hex_op(op) + ")";
  return "opcode " + hex_op(op);
}

// ---------------------------------------------------------------------------------------------
// Writing

class Out {
 public:
  explicit Out(std::vector<std::uint8_t>& b) : b_(b) {}
  void u8(std::uint8_t v) { b_.push_back(v); }
  void u16(std::uint16_t v) { le(v, 2); }
  void u32(std::uint32_t v) { le(v, 4); }
  void u64(std::uint64_t v) { le(v, 8); }
  void raw(const void* p, std::size_t n) {
    const auto* q = static_cast<const std::uint8_t*>(p);
    b_.insert(b_.end(), q, q + n);
  }
  void str(const std::string& s) {
    u32(len32(s.size()));
    raw(s.data(), s.size());
  }
  void str_map(const std::map<std::string, std::string>& m) {
    std::uint64_t n = 0;
    for (const auto& [k, v] : m) n += 8 + k.size() + v.size();
    u32(len32(n));
    for (const auto& [k, v] : m) {
      str(k);
      str(v);
    }
  }

 private:
  static std::uint32_t len32(std::uint64_t n) {
    if (n > std::numeric_limits<std::uint32_t>::max())
      throw std::length_error("MCAP field longer than 4 GiB");
    return static_cast<std::uint32_t>(n);
  }
  void le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  std::vector<std::uint8_t>& b_;
};

// Appends one whole record (opcode, length, content) to b.
void put_record(std::vector<std::uint8_t>& b, std::uint8_t op, const std::vector<std::uint8_t>& content) {
  Out o(b);
  o.u8(op);
  o.u64(content.size());
  o.raw(content.data(), content.size());
}

std::vector<std::uint8_t> schema_content(const McapSchema& s) {
  std::vector<std::uint8_t> c;
  Out o(c);
  o.u16(s.id);
  o.str(s.name);
  o.str(s.encoding);
  o.str(s.data);
  return c;
}

std::vector<std::uint8_t> channel_content(const McapChannel& ch) {
  std::vector<std::uint8_t> c;
  Out o(c);
  o.u16(ch.id);
  o.u16(ch.schema_id);
  o.str(ch.topic);
  o.str(ch.message_encoding);
  o.str_map(ch.metadata);
  return c;
}

struct ChunkIndexEntry {
  std::uint64_t start_time = 0, end_time = 0;
  std::uint64_t offset = 0, length = 0;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::uint64_t records_size = 0;     // uncompressed
  std::uint64_t compressed_size = 0;  // as stored in the Chunk record
  std::string compression;
};

// Frees a zstd compression context (for std::unique_ptr).
struct CCtxFree {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};

struct MetadataIndexEntry {
  std::uint64_t offset = 0, length = 0;
  std::string name;
};

}  // namespace

struct McapWriter::Impl {
  std::string path;
  Options options;
  std::FILE* file = nullptr;
  bool closed = false;
  std::uint64_t pos = 0;          // bytes written so far
  bool in_summary = false;        // after Data End: bytes go into summary_crc, not data_crc
  std::uint32_t data_crc = 0;     // over every byte before Data End
  std::uint32_t summary_crc = 0;  // over every byte from summary_start on
  std::vector<McapSchema> schemas;
  std::vector<McapChannel> channels;
  McapStatistics stats;
  // The open chunk.
  std::vector<std::uint8_t> chunk;
  std::uint64_t chunk_start_time = 0, chunk_end_time = 0;
  bool chunk_has_messages = false;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_message_index;
  std::vector<ChunkIndexEntry> chunk_indexes;
  std::vector<MetadataIndexEntry> metadata_indexes;
  // zstd chunks: the context (reused from chunk to chunk) and the buffer of the compressed records.
  std::unique_ptr<ZSTD_CCtx, CCtxFree> cctx;
  std::vector<std::uint8_t> compressed;

  void emit(const std::uint8_t* p, std::size_t n) {
    if (n == 0) return;
    if (std::fwrite(p, 1, n, file) != n) {
      throw McapError("cannot write " + path + ": " + std::strerror(errno), pos);
    }
    if (in_summary) {
      summary_crc = crc32_of(p, n, summary_crc);
    } else {
      data_crc = crc32_of(p, n, data_crc);
    }
    pos += n;
  }
  void emit(const std::vector<std::uint8_t>& b) { emit(b.data(), b.size()); }

  void check_open() const {
    if (closed) throw std::logic_error("McapWriter: used after close()");
  }

  void maybe_flush_chunk() {
    if (chunk.size() >= options.chunk_size) flush_chunk();
  }

  // Compresses chunk into compressed (one zstd frame, with its content size) at the options' level.
  void compress_chunk() {
    if (!cctx) {
      cctx.reset(ZSTD_createCCtx());
      if (!cctx) throw std::bad_alloc();
      const std::size_t r =
          ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_compressionLevel, options.compression_level);
      if (ZSTD_isError(r))
        throw McapError(std::string("zstd: cannot set the level: ") + ZSTD_getErrorName(r), pos);
    }
    compressed.resize(ZSTD_compressBound(chunk.size()));
    const std::size_t n =
        ZSTD_compress2(cctx.get(), compressed.data(), compressed.size(), chunk.data(), chunk.size());
    if (ZSTD_isError(n))
      throw McapError(std::string("zstd compression failed: ") + ZSTD_getErrorName(n), pos);
    compressed.resize(n);
  }

  // Writes the open chunk (if it holds any record), compressed as the options say, and its Message
  // Index records (whose offsets count into the uncompressed records).
  void flush_chunk() {
    if (chunk.empty()) return;
    ChunkIndexEntry ix;
    ix.start_time = chunk_has_messages ? chunk_start_time : 0;
    ix.end_time = chunk_has_messages ? chunk_end_time : 0;
    ix.offset = pos;
    ix.records_size = chunk.size();
    ix.compression = options.compression;
    const bool zstd = ix.compression == "zstd";
    if (zstd) compress_chunk();
    const std::vector<std::uint8_t>& stored = zstd ? compressed : chunk;
    ix.compressed_size = stored.size();
    std::vector<std::uint8_t> head;
    Out o(head);
    const std::uint64_t content_len = 8 + 8 + 8 + 4 + 4 + ix.compression.size() + 8 + stored.size();
    o.u8(kChunk);
    o.u64(content_len);
    o.u64(ix.start_time);
    o.u64(ix.end_time);
    o.u64(chunk.size());
    o.u32(crc32_of(chunk.data(), chunk.size()));
    o.str(ix.compression);
    o.u64(stored.size());
    emit(head);
    emit(stored);
    ix.length = kRecordHead + content_len;
    const std::uint64_t index_start = pos;
    for (const auto& [channel_id, entries] : chunk_message_index) {
      std::vector<std::uint8_t> c;
      Out mo(c);
      mo.u16(channel_id);
      mo.u32(static_cast<std::uint32_t>(entries.size() * 16));
      for (const auto& [log_time, offset] : entries) {
        mo.u64(log_time);
        mo.u64(offset);
      }
      std::vector<std::uint8_t> rec;
      put_record(rec, kMessageIndex, c);
      ix.message_index_offsets[channel_id] = pos;
      emit(rec);
    }
    ix.message_index_length = pos - index_start;
    chunk_indexes.push_back(std::move(ix));
    ++stats.chunk_count;
    chunk.clear();
    chunk_message_index.clear();
    chunk_has_messages = false;
    chunk_start_time = chunk_end_time = 0;
  }

  void finish() {
    flush_chunk();
    // Data End: the CRC of every byte before it.
    {
      std::vector<std::uint8_t> c;
      Out(c).u32(data_crc);
      std::vector<std::uint8_t> rec;
      put_record(rec, kDataEnd, c);
      emit(rec);
    }
    in_summary = true;
    summary_crc = 0;
    const std::uint64_t summary_start = pos;
    struct Group {
      std::uint8_t op;
      std::uint64_t start, length;
    };
    std::vector<Group> groups;
    auto group = [&](std::uint8_t op, const std::vector<std::vector<std::uint8_t>>& contents) {
      if (contents.empty()) return;
      const std::uint64_t start = pos;
      for (const auto& c : contents) {
        std::vector<std::uint8_t> rec;
        put_record(rec, op, c);
        emit(rec);
      }
      groups.push_back({op, start, pos - start});
    };
    {
      std::vector<std::vector<std::uint8_t>> cs;
      for (const auto& s : schemas) cs.push_back(schema_content(s));
      group(kSchema, cs);
    }
    {
      std::vector<std::vector<std::uint8_t>> cs;
      for (const auto& ch : channels) cs.push_back(channel_content(ch));
      group(kChannel, cs);
    }
    {
      std::vector<std::uint8_t> c;
      Out o(c);
      o.u64(stats.message_count);
      o.u16(static_cast<std::uint16_t>(schemas.size()));
      o.u32(static_cast<std::uint32_t>(channels.size()));
      o.u32(0);  // attachments
      o.u32(stats.metadata_count);
      o.u32(stats.chunk_count);
      o.u64(stats.message_count ? stats.message_start_time : 0);
      o.u64(stats.message_count ? stats.message_end_time : 0);
      o.u32(static_cast<std::uint32_t>(stats.channel_message_counts.size() * 10));
      for (const auto& [id, n] : stats.channel_message_counts) {
        o.u16(id);
        o.u64(n);
      }
      group(kStatistics, {c});
    }
    {
      std::vector<std::vector<std::uint8_t>> cs;
      for (const auto& ix : chunk_indexes) {
        std::vector<std::uint8_t> c;
        Out o(c);
        o.u64(ix.start_time);
        o.u64(ix.end_time);
        o.u64(ix.offset);
        o.u64(ix.length);
        o.u32(static_cast<std::uint32_t>(ix.message_index_offsets.size() * 10));
        for (const auto& [id, off] : ix.message_index_offsets) {
          o.u16(id);
          o.u64(off);
        }
        o.u64(ix.message_index_length);
        o.str(ix.compression);
        o.u64(ix.compressed_size);
        o.u64(ix.records_size);
        cs.push_back(std::move(c));
      }
      group(kChunkIndex, cs);
    }
    {
      std::vector<std::vector<std::uint8_t>> cs;
      for (const auto& ix : metadata_indexes) {
        std::vector<std::uint8_t> c;
        Out o(c);
        o.u64(ix.offset);
        o.u64(ix.length);
        o.str(ix.name);
        cs.push_back(std::move(c));
      }
      group(kMetadataIndex, cs);
    }
    const std::uint64_t summary_offset_start = pos;
    for (const auto& g : groups) {
      std::vector<std::uint8_t> c;
      Out o(c);
      o.u8(g.op);
      o.u64(g.start);
      o.u64(g.length);
      std::vector<std::uint8_t> rec;
      put_record(rec, kSummaryOffset, c);
      emit(rec);
    }
    // Footer: its summary_crc covers the summary through the footer's summary_offset_start.
    std::vector<std::uint8_t> footer;
    Out o(footer);
    o.u8(kFooter);
    o.u64(8 + 8 + 4);
    o.u64(summary_start);
    o.u64(groups.empty() ? 0 : summary_offset_start);
    const std::uint32_t crc = crc32_of(footer.data(), footer.size(), summary_crc);
    o.u32(crc);
    emit(footer);
    emit(kMagic, sizeof kMagic);
  }
};

McapWriter::McapWriter(const std::string& path, const Options& options) : impl_(std::make_unique<Impl>()) {
  if (options.compression != "" && options.compression != "zstd") {
    throw std::invalid_argument("McapWriter: unsupported compression \"" + options.compression +
                                "\" (only \"\" or \"zstd\")");
  }
  if (options.compression == "zstd" &&
      (options.compression_level < ZSTD_minCLevel() || options.compression_level > ZSTD_maxCLevel())) {
    throw std::invalid_argument("McapWriter: zstd compression_level " +
                                std::to_string(options.compression_level) + " outside " +
                                std::to_string(ZSTD_minCLevel()) + " .. " + std::to_string(ZSTD_maxCLevel()));
  }
  impl_->path = path;
  impl_->options = options;
  impl_->file = std::fopen(path.c_str(), "wb");
  if (!impl_->file) throw McapError("cannot open " + path + " for writing: " + std::strerror(errno), 0);
  std::setvbuf(impl_->file, nullptr, _IOFBF, 1 << 16);
  try {
    impl_->emit(kMagic, sizeof kMagic);
    std::vector<std::uint8_t> c;
    Out o(c);
    o.str(options.profile);
    o.str(options.library);
    std::vector<std::uint8_t> rec;
    put_record(rec, kHeader, c);
    impl_->emit(rec);
  } catch (...) {
    std::fclose(impl_->file);
    impl_->file = nullptr;
    impl_->closed = true;
    throw;
  }
}

McapWriter::~McapWriter() {
  try {
    close();
  } catch (...) {
  }
}

std::uint16_t McapWriter::add_schema(const std::string& name, const std::string& encoding,
                                     const std::string& data) {
  impl_->check_open();
  if (impl_->schemas.size() >= 0xFFFF) throw std::length_error("McapWriter: too many schemas");
  McapSchema s;
  s.id = static_cast<std::uint16_t>(impl_->schemas.size() + 1);
  s.name = name;
  s.encoding = encoding;
  s.data = data;
  put_record(impl_->chunk, kSchema, schema_content(s));
  impl_->schemas.push_back(s);
  impl_->maybe_flush_chunk();
  return s.id;
}

std::uint16_t McapWriter::add_channel(std::uint16_t schema_id, const std::string& topic,
                                      const std::string& message_encoding,
                                      const std::map<std::string, std::string>& metadata) {
  impl_->check_open();
  if (schema_id > impl_->schemas.size()) {
    throw std::invalid_argument("McapWriter: unknown schema id " + std::to_string(schema_id));
  }
  if (impl_->channels.size() >= 0xFFFF) throw std::length_error("McapWriter: too many channels");
  McapChannel ch;
  ch.id = static_cast<std::uint16_t>(impl_->channels.size() + 1);
  ch.schema_id = schema_id;
  ch.topic = topic;
  ch.message_encoding = message_encoding;
  ch.metadata = metadata;
  put_record(impl_->chunk, kChannel, channel_content(ch));
  impl_->channels.push_back(ch);
  impl_->maybe_flush_chunk();
  return ch.id;
}

void McapWriter::write(const McapMessage& m) {
  impl_->check_open();
  if (m.channel_id == 0 || m.channel_id > impl_->channels.size()) {
    throw std::invalid_argument("McapWriter: unknown channel id " + std::to_string(m.channel_id));
  }
  Impl& w = *impl_;
  const std::uint64_t offset = w.chunk.size();
  Out o(w.chunk);
  o.u8(kMessage);
  o.u64(2 + 4 + 8 + 8 + m.data.size());
  o.u16(m.channel_id);
  o.u32(m.sequence);
  o.u64(m.log_time);
  o.u64(m.publish_time);
  o.raw(m.data.data(), m.data.size());
  w.chunk_message_index[m.channel_id].emplace_back(m.log_time, offset);
  if (!w.chunk_has_messages) {
    w.chunk_start_time = w.chunk_end_time = m.log_time;
    w.chunk_has_messages = true;
  } else {
    w.chunk_start_time = std::min(w.chunk_start_time, m.log_time);
    w.chunk_end_time = std::max(w.chunk_end_time, m.log_time);
  }
  if (w.stats.message_count == 0) {
    w.stats.message_start_time = w.stats.message_end_time = m.log_time;
  } else {
    w.stats.message_start_time = std::min(w.stats.message_start_time, m.log_time);
    w.stats.message_end_time = std::max(w.stats.message_end_time, m.log_time);
  }
  ++w.stats.message_count;
  ++w.stats.channel_message_counts[m.channel_id];
  w.maybe_flush_chunk();
}

void McapWriter::add_metadata(const McapMetadata& m) {
  impl_->check_open();
  impl_->flush_chunk();
  std::vector<std::uint8_t> c;
  Out o(c);
  o.str(m.name);
  o.str_map(m.entries);
  std::vector<std::uint8_t> rec;
  put_record(rec, kMetadata, c);
  impl_->metadata_indexes.push_back({impl_->pos, rec.size(), m.name});
  impl_->emit(rec);
  ++impl_->stats.metadata_count;
}

void McapWriter::close() {
  Impl& w = *impl_;
  if (w.closed) return;
  w.closed = true;
  try {
    w.finish();
  } catch (...) {
    std::fclose(w.file);
    w.file = nullptr;
    throw;
  }
  const bool flush_failed = std::fflush(w.file) != 0;
  const int flush_errno = errno;
  const bool close_failed = std::fclose(w.file) != 0;
  w.file = nullptr;
  if (flush_failed || close_failed) {
    throw McapError("cannot write " + w.path + ": " + std::strerror(flush_failed ? flush_errno : errno),
                    w.pos);
  }
}

std::uint64_t McapWriter::message_count() const { return impl_->stats.message_count; }

std::uint64_t McapWriter::bytes_written() const { return impl_->pos; }

// ---------------------------------------------------------------------------------------------
// Reading

namespace {

// Whether p[0, n) is well-formed UTF-8 (no overlong forms, surrogates or code points > U+10FFFF).
bool valid_utf8(const std::uint8_t* p, std::uint64_t n) {
  for (std::uint64_t i = 0; i < n;) {
    const std::uint8_t c = p[i];
    int len = 0;
    std::uint8_t lo = 0x80, hi = 0xBF;  // the allowed range of the second byte
    if (c < 0x80) {
      ++i;
      continue;
    } else if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;
      if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;
    } else {
      return false;
    }
    if (n - i < static_cast<std::uint64_t>(len) || p[i + 1] < lo || p[i + 1] > hi) return false;
    for (int k = 2; k < len; ++k) {
      if ((p[i + k] & 0xC0) != 0x80) return false;
    }
    i += len;
  }
  return true;
}

// The fields of one record's content [pos, end), as absolute file offsets.
class Fields {
 public:
  Fields(const std::uint8_t* file, std::uint64_t begin, std::uint64_t end, std::uint8_t op)
      : d_(file), pos_(begin), end_(end), op_(op) {}

  std::uint64_t pos() const { return pos_; }
  std::uint64_t left() const { return end_ - pos_; }
  bool done() const { return pos_ == end_; }

  std::uint8_t u8() { return static_cast<std::uint8_t>(le(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(le(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(le(4)); }
  std::uint64_t u64() { return le(8); }

  std::string str() {
    const std::uint64_t at = pos_;
    const std::uint32_t n = u32();
    if (n > left()) {
      throw McapError(
          op_name(op_) + " record: string of " + std::to_string(n) + " bytes runs past the end of the record",
          at);
    }
    if (!valid_utf8(d_ + pos_, n)) throw McapError(op_name(op_) + " record: a string that is not UTF-8", at);
    std::string s(reinterpret_cast<const char*>(d_ + pos_), n);
    pos_ += n;
    return s;
  }
  // A u32 or u64 length prefix and that many bytes: returns (offset of the bytes, length).
  std::pair<std::uint64_t, std::uint64_t> bytes(bool long_prefix) {
    const std::uint64_t at = pos_;
    const std::uint64_t n = long_prefix ? u64() : u32();
    if (n > left()) {
      throw McapError(
          op_name(op_) + " record: " + std::to_string(n) + " bytes field runs past the end of the record",
          at);
    }
    const std::uint64_t start = pos_;
    pos_ += n;
    return {start, n};
  }
  // A u32 byte length, then that many bytes as a nested field list.
  Fields sub() {
    auto [start, n] = bytes(false);
    return Fields(d_, start, start + n, op_);
  }
  std::map<std::string, std::string> str_map() {
    const std::uint64_t at = pos_;
    Fields f = sub();
    std::map<std::string, std::string> m;
    while (!f.done()) {
      std::string k = f.str();
      std::string v = f.str();
      if (!m.emplace(std::move(k), std::move(v)).second) {
        throw McapError(op_name(op_) + " record: duplicate key in a map", at);
      }
    }
    return m;
  }
  std::map<std::uint16_t, std::uint64_t> u16_u64_map() {
    const std::uint64_t at = pos_;
    Fields f = sub();
    std::map<std::uint16_t, std::uint64_t> m;
    while (!f.done()) {
      const std::uint16_t k = f.u16();
      const std::uint64_t v = f.u64();
      if (!m.emplace(k, v).second) throw McapError(op_name(op_) + " record: duplicate key in a map", at);
    }
    return m;
  }
  void finish() const {
    if (pos_ != end_) {
      throw McapError(
          op_name(op_) + " record has " + std::to_string(end_ - pos_) + " bytes after its last field", pos_);
    }
  }

 private:
  std::uint64_t le(int n) {
    if (left() < static_cast<std::uint64_t>(n)) {
      throw McapError(op_name(op_) + " record: field runs past the end of the record (needs " +
                          std::to_string(n) + " bytes, " + std::to_string(left()) + " left)",
                      pos_);
    }
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(d_[pos_ + i]) << (8 * i);
    pos_ += n;
    return v;
  }

  const std::uint8_t* d_;
  std::uint64_t pos_, end_;
  std::uint8_t op_;
};

struct Record {
  std::uint8_t op = 0;
  std::uint64_t offset = 0;   // of the opcode
  std::uint64_t content = 0;  // of the content
  std::uint64_t end = 0;      // one past the content
  std::uint64_t length() const { return end - offset; }
};

struct ChunkInfo {
  std::uint64_t offset = 0, length = 0;
  std::uint64_t start_time = 0, end_time = 0, uncompressed_size = 0, records_size = 0;
  std::string compression;
  std::uint64_t records_offset = 0;  // file offset of the chunk's records
  std::map<std::uint64_t, std::pair<std::uint16_t, std::uint64_t>> messages;  // offset -> (channel, log_time)
  std::map<std::uint16_t, std::uint64_t> index_offsets;                       // its Message Index records
  std::uint64_t index_length = 0;
  bool indexed = false;  // a Chunk Index points at it
};

struct AttachmentInfo {
  std::uint64_t length = 0, log_time = 0, create_time = 0, data_size = 0;
  std::string name, media_type;
};

class Parser {
 public:
  Parser(const std::uint8_t* d, std::size_t size, bool recover = false) : d_(d), size_(size), recover_(recover) {}

  McapFile run() {
    if (size_ < sizeof kMagic || std::memcmp(d_, kMagic, sizeof kMagic) != 0) {
      throw McapError(size_ < sizeof kMagic ? "file too short for the MCAP magic" : "bad MCAP magic", 0);
    }
    std::uint64_t pos = sizeof kMagic;
    Record header = next(pos, size_, "the file");
    if (header.op != kHeader)
      throw McapError("first record is " + op_name(header.op) + ", not a Header", pos);
    {
      Fields f = fields(header);
      out_.profile = f.str();
      out_.library = f.str();
      f.finish();
    }
    pos = header.end;
    if (recover_) {
      recover_data_section(pos);
      return std::move(out_);
    }
    data_section(pos);
    summary_section(pos);
    return std::move(out_);
  }

 private:
  Fields fields(const Record& r) const { return Fields(d_, r.content, r.end, r.op); }

  // The record at pos, which must fit before limit.
  Record next(std::uint64_t pos, std::uint64_t limit, const char* where) const {
    if (limit - pos < kRecordHead) {
      throw McapError("truncated record: " + std::to_string(limit - pos) + " bytes left before the end of " +
                          where + ", a record needs at least 9",
                      pos);
    }
    Record r;
    r.op = d_[pos];
    std::uint64_t len = 0;
    for (int i = 0; i < 8; ++i) len |= static_cast<std::uint64_t>(d_[pos + 1 + i]) << (8 * i);
    if (len > limit - pos - kRecordHead) {
      std::string end = std::string(where) == "the file"
                            ? "the file (size " + std::to_string(size_) + ")"
                            : std::string(where) + " (ending at offset " + std::to_string(limit) + ")";
      throw McapError("truncated record: opcode " + hex_op(r.op) + " length " + std::to_string(len) +
                          " runs past the end of " + end,
                      pos);
    }
    r.offset = pos;
    r.content = pos + kRecordHead;
    r.end = r.content + len;
    return r;
  }

  // Schema and Channel records, wherever they are: each id's content must stay the same.
  void schema(const Record& r) {
    Fields f = fields(r);
    McapSchema s;
    s.id = f.u16();
    s.name = f.str();
    s.encoding = f.str();
    auto [start, n] = f.bytes(false);
    s.data.assign(reinterpret_cast<const char*>(d_ + start), n);
    f.finish();
    if (s.id == 0) throw McapError("Schema record with the reserved id 0", r.offset);
    if (const McapSchema* old = out_.schema(s.id)) {
      if (old->name != s.name || old->encoding != s.encoding || old->data != s.data) {
        throw McapError(
            "Schema " + std::to_string(s.id) + " differs from an earlier Schema record of that id", r.offset);
      }
      return;
    }
    out_.schemas.push_back(std::move(s));
  }

  void channel(const Record& r) {
    Fields f = fields(r);
    McapChannel c;
    c.id = f.u16();
    c.schema_id = f.u16();
    c.topic = f.str();
    c.message_encoding = f.str();
    c.metadata = f.str_map();
    f.finish();
    if (c.schema_id != 0 && !out_.schema(c.schema_id)) {
      throw McapError(
          "Channel " + std::to_string(c.id) + " refers to unknown schema " + std::to_string(c.schema_id),
          r.offset);
    }
    if (const McapChannel* old = out_.channel(c.id)) {
      if (old->schema_id != c.schema_id || old->topic != c.topic ||
          old->message_encoding != c.message_encoding || old->metadata != c.metadata) {
        throw McapError(
            "Channel " + std::to_string(c.id) + " differs from an earlier Channel record of that id",
            r.offset);
      }
      return;
    }
    out_.channels.push_back(std::move(c));
  }

  void message(const Record& r) {
    Fields f = fields(r);
    McapMessage m;
    m.channel_id = f.u16();
    m.sequence = f.u32();
    m.log_time = f.u64();
    m.publish_time = f.u64();
    m.data.assign(d_ + f.pos(), d_ + r.end);
    if (!out_.channel(m.channel_id)) {
      throw McapError("Message on unknown channel " + std::to_string(m.channel_id), r.offset);
    }
    if (out_.messages.empty()) {
      start_time_ = end_time_ = m.log_time;
    } else {
      start_time_ = std::min(start_time_, m.log_time);
      end_time_ = std::max(end_time_, m.log_time);
    }
    ++channel_counts_[m.channel_id];
    out_.messages.push_back(std::move(m));
  }

  void chunk(const Record& r) {
    Fields f = fields(r);
    ChunkInfo c;
    c.offset = r.offset;
    c.length = r.length();
    c.start_time = f.u64();
    c.end_time = f.u64();
    c.uncompressed_size = f.u64();
    const std::uint32_t crc = f.u32();
    c.compression = f.str();
    auto [start, n] = f.bytes(true);
    f.finish();
    c.records_offset = start;
    c.records_size = n;
    if (c.compression.empty()) {
      if (c.uncompressed_size != n) {
        throw McapError("Chunk uncompressed_size " + std::to_string(c.uncompressed_size) + " != its " +
                            std::to_string(n) + " bytes of records",
                        r.offset);
      }
      if (crc != 0 && crc32_of(d_ + start, n) != crc) throw McapError("chunk CRC mismatch", r.offset);
      chunk_records(c, start, n);
    } else if (c.compression == "zstd") {
      const std::vector<std::uint8_t> records = unzstd(r, c.uncompressed_size, start, n);
      if (crc != 0 && crc32_of(records.data(), records.size()) != crc) {
        throw McapError("chunk CRC mismatch (of the decompressed records)", r.offset);
      }
      // The records are parsed in their own buffer (d_ points there meanwhile), whose offsets are
      // not the file's: a fault among them is reported at the Chunk record, naming its offset
      // within the records.
      struct Restore {
        const std::uint8_t*& d;
        const std::uint8_t* file;
        ~Restore() { d = file; }
      } restore{d_, d_};
      d_ = records.data();
      try {
        chunk_records(c, 0, records.size());
      } catch (const McapError& e) {
        std::string what = e.what();
        const std::string suffix = " at offset " + std::to_string(e.offset());
        if (what.size() >= suffix.size() &&
            what.compare(what.size() - suffix.size(), suffix.size(), suffix) == 0) {
          what.resize(what.size() - suffix.size());
        }
        throw McapError(
            what + " (at offset " + std::to_string(e.offset()) + " of the zstd chunk's decompressed records)",
            r.offset);
      }
    } else {
      throw McapError("Chunk compression \"" + c.compression + "\" is not supported (only \"\" and \"zstd\")",
                      r.offset);
    }
    // The chunk's times are its messages' earliest and latest log times (0 / 0 without messages).
    bool any = false;
    std::uint64_t lo = 0, hi = 0;
    for (const auto& entry : c.messages) {
      const std::uint64_t t = entry.second.second;
      lo = any ? std::min(lo, t) : t;
      hi = any ? std::max(hi, t) : t;
      any = true;
    }
    if (c.start_time != lo || c.end_time != hi) {
      throw McapError("Chunk message_start_time / message_end_time " + std::to_string(c.start_time) + " / " +
                          std::to_string(c.end_time) + " differ from its messages' " + std::to_string(lo) +
                          " / " + std::to_string(hi),
                      r.offset);
    }
    chunks_.emplace(r.offset, std::move(c));
  }

  // The zstd data d_[start, start + n) of the Chunk record r, decompressed: exactly declared bytes.
  std::vector<std::uint8_t> unzstd(const Record& r, std::uint64_t declared, std::uint64_t start,
                                   std::uint64_t n) const {
    // Nothing is allocated for a size the data cannot hold: a zstd block needs at least 4 bytes (an
    // RLE block) for at most 128 KiB, so n bytes hold at most 32768 n + 128 KiB. (A fuzzer's file
    // declared 1 GiB in a 394-byte file.) Recorder chunks are 1 MB; a message up to 256 MiB.
    constexpr std::uint64_t kMaxUncompressed = std::uint64_t{256} << 20;
    if (declared > kMaxUncompressed) {
      throw McapError("Chunk uncompressed_size " + std::to_string(declared) + " is above the 256 MiB limit",
                      r.offset);
    }
    if (declared > 32768 * n + (std::uint64_t{128} << 10)) {
      throw McapError("Chunk uncompressed_size " + std::to_string(declared) + " is more than its " +
                          std::to_string(n) + " bytes of zstd data can hold",
                      r.offset);
    }
    const void* src = d_ + start;
    // A single frame that states its content size must state the declared one.
    const unsigned long long frame_size = ZSTD_getFrameContentSize(src, n);
    if (frame_size != ZSTD_CONTENTSIZE_ERROR && frame_size != ZSTD_CONTENTSIZE_UNKNOWN &&
        ZSTD_findFrameCompressedSize(src, n) == n && frame_size != declared) {
      throw McapError("Chunk uncompressed_size " + std::to_string(declared) + " but its zstd frame holds " +
                          std::to_string(frame_size) + " bytes",
                      r.offset);
    }
    std::vector<std::uint8_t> out(static_cast<std::size_t>(declared));
    std::uint8_t spare = 0;  // a valid destination for an empty chunk
    const std::size_t got = ZSTD_decompress(declared ? out.data() : &spare, out.size(), src, n);
    if (ZSTD_isError(got)) {
      throw McapError(std::string("chunk zstd data does not decompress: ") + ZSTD_getErrorName(got),
                      r.offset);
    }
    if (got != declared) {
      throw McapError("Chunk uncompressed_size " + std::to_string(declared) + " but its zstd data holds " +
                          std::to_string(got) + " bytes",
                      r.offset);
    }
    return out;
  }

  // The records d_[start, start + n) of the chunk c: Schema, Channel and Message records (unknown
  // opcodes skipped); c.messages learns each message's offset (from start), channel and log time.
  void chunk_records(ChunkInfo& c, std::uint64_t start, std::uint64_t n) {
    for (std::uint64_t p = start; p < start + n;) {
      Record in = next(p, start + n, "the chunk's records");
      switch (in.op) {
        case kSchema:
          schema(in);
          break;
        case kChannel:
          channel(in);
          break;
        case kMessage: {
          message(in);
          const McapMessage& m = out_.messages.back();
          c.messages[in.offset - start] = {m.channel_id, m.log_time};
          break;
        }
        default:
          if (known(in.op)) throw McapError(op_name(in.op) + " record inside a Chunk", in.offset);
          break;  // unknown opcodes are skipped
      }
      p = in.end;
    }
  }

  void message_index(const Record& r) {
    if (!open_chunk_) throw McapError("Message Index record that does not follow a Chunk", r.offset);
    ChunkInfo& c = *open_chunk_;
    Fields f = fields(r);
    const std::uint16_t channel_id = f.u16();
    Fields entries = f.sub();
    f.finish();
    while (!entries.done()) {
      const std::uint64_t log_time = entries.u64();
      const std::uint64_t offset = entries.u64();
      auto it = c.messages.find(offset);
      if (it == c.messages.end()) {
        throw McapError("Message Index entry offset " + std::to_string(offset) +
                            " is not a Message record in the chunk at offset " + std::to_string(c.offset),
                        r.offset);
      }
      if (it->second.first != channel_id || it->second.second != log_time) {
        throw McapError("Message Index entry (channel " + std::to_string(channel_id) + ", log_time " +
                            std::to_string(log_time) + ") points at a Message of channel " +
                            std::to_string(it->second.first) + ", log_time " +
                            std::to_string(it->second.second),
                        r.offset);
      }
    }
    if (!c.index_offsets.emplace(channel_id, r.offset).second) {
      throw McapError(
          "second Message Index record of channel " + std::to_string(channel_id) + " for one chunk",
          r.offset);
    }
    c.index_length += r.length();
  }

  void attachment(const Record& r) {
    Fields f = fields(r);
    AttachmentInfo a;
    a.length = r.length();
    a.log_time = f.u64();
    a.create_time = f.u64();
    a.name = f.str();
    a.media_type = f.str();
    a.data_size = f.bytes(true).second;
    const std::uint64_t crc_at = f.pos();
    const std::uint32_t crc = f.u32();
    f.finish();
    if (crc != 0 && crc32_of(d_ + r.content, crc_at - r.content) != crc) {
      throw McapError("Attachment CRC mismatch", r.offset);
    }
    attachments_.emplace(r.offset, std::move(a));
  }

  void metadata(const Record& r) {
    Fields f = fields(r);
    McapMetadata m;
    m.name = f.str();
    m.entries = f.str_map();
    f.finish();
    metadata_.emplace(r.offset, std::make_pair(r.length(), m.name));
    out_.metadata.push_back(std::move(m));
  }

  static bool known(std::uint8_t op) { return op >= kHeader && op <= kDataEnd; }

  void data_section(std::uint64_t& pos) {
    for (;;) {
      Record r = next(pos, size_, "the file");
      if (r.op != kMessageIndex) open_chunk_ = nullptr;
      switch (r.op) {
        case kSchema:
          schema(r);
          break;
        case kChannel:
          channel(r);
          break;
        case kMessage:
          message(r);
          break;
        case kChunk:
          chunk(r);
          open_chunk_ = &chunks_.at(r.offset);
          ++out_.chunk_count;
          break;
        case kMessageIndex:
          message_index(r);
          break;
        case kAttachment:
          attachment(r);
          break;
        case kMetadata:
          metadata(r);
          break;
        case kDataEnd: {
          Fields f = fields(r);
          const std::uint32_t crc = f.u32();
          f.finish();
          if (crc != 0 && crc32_of(d_, r.offset) != crc)
            throw McapError("data section CRC mismatch", r.offset);
          pos = r.end;
          return;
        }
        case kFooter:
          throw McapError("Footer without a Data End record before it", r.offset);
        default:
          if (known(r.op)) throw McapError(op_name(r.op) + " record in the data section", r.offset);
          break;  // unknown opcodes are skipped
      }
      pos = r.end;
    }
  }

  // As mcap recover does: the data section's records up to the first one that is cut or broken
  // (a recorder killed mid-chunk), without the summary; that record and what follows are left
  // out, the statistics are counted from what was read.
  void recover_data_section(std::uint64_t pos) {
    for (;;) {
      const std::size_t n_messages = out_.messages.size(), n_schemas = out_.schemas.size(),
                        n_channels = out_.channels.size(), n_metadata = out_.metadata.size(), n_chunks = out_.chunk_count;
      try {
        if (pos >= size_) break;
        const Record r = next(pos, size_, "the file");
        if (r.op == kDataEnd || r.op == kFooter) break;
        if (r.op != kMessageIndex) open_chunk_ = nullptr;
        switch (r.op) {
          case kSchema: schema(r); break;
          case kChannel: channel(r); break;
          case kMessage: message(r); break;
          case kChunk:
            chunk(r);
            open_chunk_ = &chunks_.at(r.offset);
            ++out_.chunk_count;
            break;
          case kMessageIndex: message_index(r); break;
          case kAttachment: attachment(r); break;
          case kMetadata: metadata(r); break;
          default: break;  // a summary record out of place: left as it is
        }
        pos = r.end;
      } catch (const McapError& e) {
        out_.messages.resize(n_messages);
        out_.schemas.resize(n_schemas);
        out_.channels.resize(n_channels);
        out_.metadata.resize(n_metadata);
        out_.chunk_count = n_chunks;
        out_.recovery_note = e.what();
        break;
      }
    }
    out_.recovered = true;
    out_.recovered_bytes = pos;
    McapStatistics& st = out_.statistics;
    st = McapStatistics{};
    st.message_count = out_.messages.size();
    st.schema_count = static_cast<std::uint16_t>(out_.schemas.size());
    st.channel_count = static_cast<std::uint32_t>(out_.channels.size());
    st.metadata_count = static_cast<std::uint32_t>(out_.metadata.size());
    st.chunk_count = static_cast<std::uint32_t>(out_.chunk_count);
    for (const auto& m : out_.messages) {
      ++st.channel_message_counts[m.channel_id];
      if (st.message_start_time == 0 || m.log_time < st.message_start_time) st.message_start_time = m.log_time;
      st.message_end_time = std::max(st.message_end_time, m.log_time);
    }
  }

  void summary_section(std::uint64_t pos) {
    // Framing first: the records up to the Footer, the Footer, the trailing magic, the CRC.
    const std::uint64_t summary_first = pos;
    std::vector<Record> records;
    std::uint64_t first_summary = 0, first_offset = 0;
    Record footer;
    for (;;) {
      Record r = next(pos, size_, "the file");
      if (r.op == kFooter) {
        footer = r;
        break;
      }
      if (r.op == kSummaryOffset) {
        if (!first_offset) first_offset = r.offset;
      } else if (first_offset) {
        if (known(r.op))
          throw McapError(op_name(r.op) + " record after the Summary Offset records", r.offset);
      } else if (!first_summary) {
        first_summary = r.offset;
      }
      records.push_back(r);
      pos = r.end;
    }
    Fields ff = fields(footer);
    out_.summary_start = ff.u64();
    out_.summary_offset_start = ff.u64();
    const std::uint32_t summary_crc = ff.u32();
    ff.finish();
    const std::uint64_t tail = size_ - footer.end;
    if (tail != sizeof kMagic || std::memcmp(d_ + footer.end, kMagic, sizeof kMagic) != 0) {
      throw McapError(tail < sizeof kMagic ? "truncated trailing magic after the Footer"
                      : tail > sizeof kMagic
                          ? std::to_string(tail) + " bytes after the Footer instead of the magic"
                          : "bad trailing magic",
                      footer.end);
    }
    if (out_.summary_start != first_summary) {
      throw McapError("Footer summary_start " + std::to_string(out_.summary_start) +
                          " but the summary starts at " + std::to_string(first_summary),
                      footer.content);
    }
    if (out_.summary_offset_start != first_offset) {
      throw McapError("Footer summary_offset_start " + std::to_string(out_.summary_offset_start) +
                          " but the Summary Offset records start at " + std::to_string(first_offset),
                      footer.content + 8);
    }
    if (summary_crc != 0 &&
        crc32_of(d_ + summary_first, footer.content + 16 - summary_first) != summary_crc) {
      throw McapError("summary CRC mismatch", footer.offset);
    }

    // Content.
    std::map<std::uint64_t, std::size_t> by_offset;  // record offset -> index in records
    for (std::size_t i = 0; i < records.size(); ++i) by_offset[records[i].offset] = i;
    bool have_stats = false;
    std::uint64_t stats_offset = 0;
    for (const Record& r : records) {
      switch (r.op) {
        case kSchema:
          schema(r);
          break;
        case kChannel:
          channel(r);
          break;
        case kStatistics:
          if (have_stats) throw McapError("second Statistics record", r.offset);
          have_stats = true;
          stats_offset = r.offset;
          statistics(r);
          break;
        case kChunkIndex:
          chunk_index(r);
          break;
        case kAttachmentIndex:
          attachment_index(r);
          break;
        case kMetadataIndex:
          metadata_index(r);
          break;
        case kSummaryOffset:
          summary_offset(r, records, by_offset);
          break;
        default:
          if (known(r.op)) throw McapError(op_name(r.op) + " record in the summary section", r.offset);
          break;
      }
    }
    if (have_stats) {
      check_statistics(stats_offset);
    } else {
      McapStatistics& s = out_.statistics;
      s.message_count = out_.messages.size();
      s.schema_count = static_cast<std::uint16_t>(out_.schemas.size());
      s.channel_count = static_cast<std::uint32_t>(out_.channels.size());
      s.attachment_count = static_cast<std::uint32_t>(attachments_.size());
      s.metadata_count = static_cast<std::uint32_t>(out_.metadata.size());
      s.chunk_count = static_cast<std::uint32_t>(out_.chunk_count);
      s.message_start_time = start_time_;
      s.message_end_time = end_time_;
      s.channel_message_counts = channel_counts_;
    }
  }

  void statistics(const Record& r) {
    Fields f = fields(r);
    McapStatistics& s = out_.statistics;
    s.message_count = f.u64();
    s.schema_count = f.u16();
    s.channel_count = f.u32();
    s.attachment_count = f.u32();
    s.metadata_count = f.u32();
    s.chunk_count = f.u32();
    s.message_start_time = f.u64();
    s.message_end_time = f.u64();
    s.channel_message_counts = f.u16_u64_map();
    f.finish();
  }

  void check_statistics(std::uint64_t at) const {
    const McapStatistics& s = out_.statistics;
    auto expect = [at](const char* field, std::uint64_t got, std::uint64_t want, const char* what) {
      if (got != want) {
        throw McapError(std::string("Statistics ") + field + " " + std::to_string(got) +
                            " != " + std::to_string(want) + " " + what,
                        at);
      }
    };
    expect("message_count", s.message_count, out_.messages.size(), "messages in the file");
    expect("schema_count", s.schema_count, out_.schemas.size(), "schemas in the file");
    expect("channel_count", s.channel_count, out_.channels.size(), "channels in the file");
    expect("attachment_count", s.attachment_count, attachments_.size(), "attachments in the file");
    expect("metadata_count", s.metadata_count, out_.metadata.size(), "metadata records in the file");
    expect("chunk_count", s.chunk_count, out_.chunk_count, "chunks in the file");
    expect("message_start_time", s.message_start_time, start_time_, "(the earliest log_time)");
    expect("message_end_time", s.message_end_time, end_time_, "(the latest log_time)");
    if (!s.channel_message_counts.empty()) {  // empty: not available
      for (const auto& [id, n] : s.channel_message_counts) {
        auto it = channel_counts_.find(id);
        const std::string field = "channel_message_counts[" + std::to_string(id) + "]";
        expect(field.c_str(), n, it == channel_counts_.end() ? 0 : it->second, "messages on that channel");
      }
      for (const auto& [id, n] : channel_counts_) {
        if (!s.channel_message_counts.count(id)) {
          throw McapError("Statistics channel_message_counts lacks channel " + std::to_string(id) + " (" +
                              std::to_string(n) + " messages)",
                          at);
        }
      }
    }
  }

  void chunk_index(const Record& r) {
    Fields f = fields(r);
    const std::uint64_t start_time = f.u64();
    const std::uint64_t end_time = f.u64();
    const std::uint64_t chunk_start = f.u64();
    const std::uint64_t chunk_length = f.u64();
    const auto index_offsets = f.u16_u64_map();
    const std::uint64_t index_length = f.u64();
    const std::string compression = f.str();
    const std::uint64_t compressed_size = f.u64();
    const std::uint64_t uncompressed_size = f.u64();
    f.finish();
    auto it = chunks_.find(chunk_start);
    if (it == chunks_.end()) {
      throw McapError(
          "Chunk Index chunk_start_offset " + std::to_string(chunk_start) + " is not a Chunk record",
          r.offset);
    }
    ChunkInfo& c = it->second;
    auto fail = [&](const std::string& what) {
      throw McapError("Chunk Index for the chunk at offset " + std::to_string(chunk_start) + ": " + what,
                      r.offset);
    };
    if (c.indexed) fail("a second Chunk Index for that chunk");
    c.indexed = true;
    if (chunk_length != c.length)
      fail("chunk_length " + std::to_string(chunk_length) + " != " + std::to_string(c.length));
    if (start_time != c.start_time || end_time != c.end_time)
      fail("message start / end times differ from the chunk's");
    if (compression != c.compression) fail("compression differs from the chunk's");
    if (compressed_size != c.records_size) fail("compressed_size differs from the chunk's records");
    if (uncompressed_size != c.uncompressed_size) fail("uncompressed_size differs from the chunk's");
    if (index_length != c.index_length) {
      fail("message_index_length " + std::to_string(index_length) + " != " + std::to_string(c.index_length));
    }
    for (const auto& [id, off] : index_offsets) {
      auto mi = c.index_offsets.find(id);
      if (mi == c.index_offsets.end() || mi->second != off) {
        fail("message_index_offsets[" + std::to_string(id) + "] = " + std::to_string(off) +
             " is not that chunk's Message Index record of that channel");
      }
    }
  }

  void attachment_index(const Record& r) {
    Fields f = fields(r);
    const std::uint64_t offset = f.u64();
    AttachmentInfo a;
    a.length = f.u64();
    a.log_time = f.u64();
    a.create_time = f.u64();
    a.data_size = f.u64();
    a.name = f.str();
    a.media_type = f.str();
    f.finish();
    auto it = attachments_.find(offset);
    if (it == attachments_.end()) {
      throw McapError("Attachment Index offset " + std::to_string(offset) + " is not an Attachment record",
                      r.offset);
    }
    const AttachmentInfo& b = it->second;
    if (a.length != b.length || a.log_time != b.log_time || a.create_time != b.create_time ||
        a.data_size != b.data_size || a.name != b.name || a.media_type != b.media_type) {
      throw McapError(
          "Attachment Index differs from the Attachment record at offset " + std::to_string(offset),
          r.offset);
    }
  }

  void metadata_index(const Record& r) {
    Fields f = fields(r);
    const std::uint64_t offset = f.u64();
    const std::uint64_t length = f.u64();
    const std::string name = f.str();
    f.finish();
    auto it = metadata_.find(offset);
    if (it == metadata_.end()) {
      throw McapError("Metadata Index offset " + std::to_string(offset) + " is not a Metadata record",
                      r.offset);
    }
    if (it->second.first != length || it->second.second != name) {
      throw McapError("Metadata Index differs from the Metadata record at offset " + std::to_string(offset),
                      r.offset);
    }
  }

  void summary_offset(const Record& r, const std::vector<Record>& records,
                      const std::map<std::uint64_t, std::size_t>& by_offset) {
    Fields f = fields(r);
    const std::uint8_t op = f.u8();
    const std::uint64_t start = f.u64();
    const std::uint64_t length = f.u64();
    f.finish();
    auto it = by_offset.find(start);
    if (it == by_offset.end() || records[it->second].op == kSummaryOffset) {
      throw McapError("Summary Offset group_start " + std::to_string(start) + " is not a summary record",
                      r.offset);
    }
    if (length == 0) throw McapError("Summary Offset with an empty group", r.offset);
    std::uint64_t sum = 0;
    for (std::size_t i = it->second; sum < length; ++i) {
      if (i >= records.size() || records[i].op != op) {
        throw McapError("Summary Offset group of " + op_name(op) + " at " + std::to_string(start) +
                            " length " + std::to_string(length) +
                            " holds a record of another opcode at offset " +
                            std::to_string(i < records.size() ? records[i].offset : start + sum),
                        r.offset);
      }
      sum += records[i].length();
    }
    if (sum != length) {
      throw McapError("Summary Offset group_length " + std::to_string(length) + " ends inside a record",
                      r.offset);
    }
  }

  const std::uint8_t* d_;
  std::uint64_t size_;
  bool recover_ = false;
  McapFile out_;
  std::map<std::uint64_t, ChunkInfo> chunks_;
  ChunkInfo* open_chunk_ = nullptr;  // the chunk whose Message Index records may follow
  std::map<std::uint64_t, AttachmentInfo> attachments_;
  std::map<std::uint64_t, std::pair<std::uint64_t, std::string>> metadata_;  // offset -> (length, name)
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
  std::uint64_t start_time_ = 0, end_time_ = 0;
};

}  // namespace

McapFile parse_mcap(const std::uint8_t* bytes, std::size_t size) { return Parser(bytes, size).run(); }
McapFile recover_mcap(const std::uint8_t* bytes, std::size_t size) { return Parser(bytes, size, true).run(); }

McapFile read_mcap(const std::string& path, bool recover) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw McapError("cannot open " + path + ": " + std::strerror(errno), 0);
  const std::streamoff size = in.tellg();
  if (size < 0) throw McapError("cannot read " + path, 0);
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  in.seekg(0);
  if (!in.read(reinterpret_cast<char*>(bytes.data()), size)) throw McapError("cannot read " + path, 0);
  return recover ? recover_mcap(bytes.data(), bytes.size()) : parse_mcap(bytes.data(), bytes.size());
}

}  // namespace vsearch::record
