// Unit tests of the MCAP writer and checked reader: round trips, statistics, and byte-level
// corruptions, each expected to fail with McapError at the offset of the broken record.
#include "vsearch/record/mcap.hpp"

#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

namespace vsearch::record {
namespace {

using Bytes = std::vector<std::uint8_t>;

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

std::string temp_path(const std::string& name) {
  return ::testing::TempDir() + "mcap_test_" + name + ".mcap";
}

Bytes load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void save(const std::string& path, const Bytes& b) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

std::uint64_t get_le(const Bytes& b, std::size_t at, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(b.at(at + i)) << (8 * i);
  return v;
}

void set_le(Bytes& b, std::size_t at, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) b.at(at + i) = static_cast<std::uint8_t>(v >> (8 * i));
}

std::uint32_t crc(const Bytes& b, std::size_t from, std::size_t n) {
  return static_cast<std::uint32_t>(::crc32(0, b.data() + from, static_cast<uInt>(n)));
}

// The top-level records of a well-formed file, up to and including the Footer.
struct Rec {
  std::uint8_t op;
  std::size_t offset, length;  // length of the whole record
};
std::vector<Rec> scan(const Bytes& b) {
  std::vector<Rec> out;
  for (std::size_t p = 8; p + 9 <= b.size();) {
    const Rec r{b[p], p, static_cast<std::size_t>(9 + get_le(b, p + 1, 8))};
    out.push_back(r);
    if (r.op == 0x02) break;
    p += r.length;
  }
  return out;
}
std::vector<Rec> of_op(const Bytes& b, std::uint8_t op) {
  std::vector<Rec> out;
  for (const Rec& r : scan(b)) {
    if (r.op == op) out.push_back(r);
  }
  return out;
}
std::size_t footer_offset(const Bytes& b) { return b.size() - 8 - 29; }

// Recomputes the CRC of the (uncompressed) chunk at offset.
void fix_chunk_crc(Bytes& b, std::size_t chunk) {
  const std::size_t content = chunk + 9;
  const std::size_t records_len_at = content + 28 + 4 + get_le(b, content + 28, 4);
  const std::size_t n = get_le(b, records_len_at, 8);
  set_le(b, content + 24, crc(b, records_len_at + 8, n), 4);
}
void zero_summary_crc(Bytes& b) { set_le(b, footer_offset(b) + 9 + 16, 0, 4); }

std::size_t find(const Bytes& b, const std::string& needle) {
  auto it = std::search(b.begin(), b.end(), needle.begin(), needle.end());
  EXPECT_NE(it, b.end()) << needle;
  return static_cast<std::size_t>(it - b.begin());
}

Bytes payload(const std::string& s) { return Bytes(s.begin(), s.end()); }

// Parses b, which must throw McapError at offset want; returns the message.
std::string expect_error_at(const Bytes& b, std::uint64_t want) {
  try {
    parse_mcap(b.data(), b.size());
  } catch (const McapError& e) {
    EXPECT_EQ(e.offset(), want) << e.what();
    EXPECT_NE(std::string(e.what()).find("at offset " + std::to_string(e.offset())), std::string::npos);
    return e.what();
  }
  ADD_FAILURE() << "no McapError, expected one at offset " << want;
  return "";
}

// A small file: 2 schemas, 3 channels, 40 messages in several chunks, one metadata record.
struct Sample {
  Bytes bytes;
  std::uint64_t bytes_written = 0;
};
const Sample& sample() {
  static const Sample s = [] {
    const std::string path = temp_path("sample");
    Sample out;
    {
      McapWriter::Options o;
      o.chunk_size = 300;
      McapWriter w(path, o);
      const auto s1 = w.add_schema("vsearch::msg::A", "omgidl", "struct A { long x; };");
      const auto c1 = w.add_channel(s1, "a", "cdr", {{"qos_profile", "state"}});
      const auto c2 = w.add_channel(0, "raw", "cdr", {});
      for (std::uint32_t i = 0; i < 20; ++i) {
        w.write({c1, i, 1000 + 10 * i, 2000 + i, payload("PAYLOAD-a-" + std::to_string(i) + "-xxxxxxxx")});
        w.write({c2, i, 1005 + 10 * i, 0, payload("PAYLOAD-r-" + std::to_string(i))});
      }
      w.add_metadata({"run", {{"robot", "r1"}, {"world", "office"}}});
      const auto s2 = w.add_schema("vsearch::msg::B", "omgidl", "struct B { double y; };");
      const auto c3 = w.add_channel(s2, "b", "cdr", {});
      w.write({c3, 0, 900, 900, payload("PAYLOAD-b-0")});
      w.close();
      out.bytes_written = w.bytes_written();
    }
    out.bytes = load(path);
    std::remove(path.c_str());
    return out;
  }();
  return s;
}

bool have_python() {
  static const bool have = std::system("command -v python3 >/dev/null 2>&1") == 0;
  return have;
}

int run_checker(const std::string& path) {
  const std::string cmd =
      "python3 " VSEARCH_SOURCE_DIR "/tools/record/mcap_check.py " + path + " >/dev/null 2>&1";
  return std::system(cmd.c_str());
}

// Hand-built files, record by record.
void put(Bytes& b, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put_str(Bytes& b, const std::string& s) {
  put(b, s.size(), 4);
  b.insert(b.end(), s.begin(), s.end());
}
Bytes record(std::uint8_t op, const Bytes& content) {
  Bytes b{op};
  put(b, content.size(), 8);
  b.insert(b.end(), content.begin(), content.end());
  return b;
}
Bytes operator+(Bytes a, const Bytes& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}
Bytes magic() { return Bytes(std::begin(kMagic), std::end(kMagic)); }
Bytes header_rec() {
  Bytes c;
  put_str(c, "");
  put_str(c, "hand");
  return record(0x01, c);
}
Bytes channel_rec(std::uint16_t id, const std::string& topic) {
  Bytes c;
  put(c, id, 2);
  put(c, 0, 2);
  put_str(c, topic);
  put_str(c, "cdr");
  put(c, 0, 4);
  return record(0x04, c);
}
Bytes message_rec(std::uint16_t channel, std::uint64_t log_time, const std::string& data) {
  Bytes c;
  put(c, channel, 2);
  put(c, 7, 4);
  put(c, log_time, 8);
  put(c, log_time, 8);
  c.insert(c.end(), data.begin(), data.end());
  return record(0x05, c);
}
Bytes chunk_rec(const Bytes& records, std::uint64_t start, std::uint64_t end) {
  Bytes c;
  put(c, start, 8);
  put(c, end, 8);
  put(c, records.size(), 8);
  put(c, ::crc32(0, records.data(), static_cast<uInt>(records.size())), 4);
  put_str(c, "");
  put(c, records.size(), 8);
  return record(0x06, c + records);
}
// Data End (CRC 0: not available), no summary, Footer, magic.
Bytes tail() {
  Bytes d;
  put(d, 0, 4);
  Bytes f;
  put(f, 0, 8);
  put(f, 0, 8);
  put(f, 0, 4);
  return record(0x0F, d) + record(0x02, f) + magic();
}

// --- Round trips ---

TEST(Mcap, RoundTrip) {
  const std::string path = temp_path("round_trip");
  McapWriter::Options o;
  o.profile = "vsearch";
  o.library = "mcap_test";
  o.chunk_size = 1024;
  std::vector<McapMessage> written;
  std::uint64_t bytes_written = 0;
  {
    McapWriter w(path, o);
    const auto s1 = w.add_schema("vsearch::msg::RobotState", "omgidl", "struct RobotState { double x; };");
    const auto s2 = w.add_schema("vsearch::msg::Map", "omgidl", std::string("binary\0idl", 10));
    EXPECT_EQ(s1, 1);
    EXPECT_EQ(s2, 2);
    const auto c1 = w.add_channel(s1, "robot/state", "cdr", {{"qos_profile", "state"}, {"k", ""}});
    const auto c2 = w.add_channel(s2, "world/map", "cdr", {});
    const auto c3 = w.add_channel(0, "raw", "json", {{"a", "b"}});
    EXPECT_EQ(c1, 1);
    EXPECT_EQ(c3, 3);
    std::mt19937 rng(7);
    for (std::uint32_t i = 0; i < 60; ++i) {
      const std::uint16_t c = i % 3 == 0 ? c1 : i % 3 == 1 ? c2 : c3;
      const std::uint64_t t = 1'700'000'000'000'000'000ull + (rng() % 1'000'000);  // out of order
      Bytes data(rng() % 100);
      for (auto& x : data) x = static_cast<std::uint8_t>(rng());
      written.push_back({c, i, t, t + 5, data});
      w.write(written.back());
      if (i == 30) w.add_metadata({"mission", {{"robot", "r1"}, {"seed", "7"}}});
    }
    written.push_back({c2, 60, 5, 6, {}});  // empty data, earliest time
    w.write(written.back());
    Bytes big(3 << 20);
    for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<std::uint8_t>(i * 31 + 7);
    written.push_back({c1, 61, 1'800'000'000'000'000'000ull, 1, big});  // latest time
    w.write(written.back());
    w.write({c3, 62, 10, 11, payload("after big")});
    written.push_back({c3, 62, 10, 11, payload("after big")});
    w.add_metadata({"end", {}});
    EXPECT_EQ(w.message_count(), written.size());
    w.close();
    w.close();  // idempotent
    bytes_written = w.bytes_written();
    EXPECT_THROW(w.write(written[0]), std::logic_error);
  }
  const Bytes file = load(path);
  EXPECT_EQ(bytes_written, file.size());
  const McapFile f = read_mcap(path);
  EXPECT_EQ(f.profile, "vsearch");
  EXPECT_EQ(f.library, "mcap_test");
  ASSERT_EQ(f.schemas.size(), 2u);
  EXPECT_EQ(f.schemas[0].name, "vsearch::msg::RobotState");
  EXPECT_EQ(f.schemas[0].encoding, "omgidl");
  EXPECT_EQ(f.schemas[1].data, std::string("binary\0idl", 10));
  ASSERT_EQ(f.channels.size(), 3u);
  EXPECT_EQ(f.channels[0].topic, "robot/state");
  EXPECT_EQ(f.channels[0].schema_id, 1);
  EXPECT_EQ(f.channels[0].metadata,
            (std::map<std::string, std::string>{{"qos_profile", "state"}, {"k", ""}}));
  EXPECT_EQ(f.channels[2].schema_id, 0);
  EXPECT_EQ(f.channels[2].message_encoding, "json");
  ASSERT_NE(f.channel(2), nullptr);
  EXPECT_EQ(f.channel(2)->topic, "world/map");
  EXPECT_EQ(f.channel(9), nullptr);
  ASSERT_NE(f.schema(2), nullptr);
  EXPECT_EQ(f.schema(0), nullptr);
  ASSERT_EQ(f.messages.size(), written.size());
  for (std::size_t i = 0; i < written.size(); ++i) {
    EXPECT_EQ(f.messages[i].channel_id, written[i].channel_id) << i;
    EXPECT_EQ(f.messages[i].sequence, written[i].sequence) << i;
    EXPECT_EQ(f.messages[i].log_time, written[i].log_time) << i;
    EXPECT_EQ(f.messages[i].publish_time, written[i].publish_time) << i;
    EXPECT_EQ(f.messages[i].data, written[i].data) << i;
  }
  ASSERT_EQ(f.metadata.size(), 2u);
  EXPECT_EQ(f.metadata[0].name, "mission");
  EXPECT_EQ(f.metadata[0].entries.at("seed"), "7");
  EXPECT_TRUE(f.metadata[1].entries.empty());
  EXPECT_GT(f.chunk_count, 2u);
  EXPECT_EQ(f.chunk_count, of_op(file, 0x06).size());
  EXPECT_EQ(f.statistics.message_count, written.size());
  EXPECT_EQ(f.statistics.message_start_time, 5u);
  EXPECT_EQ(f.statistics.message_end_time, 1'800'000'000'000'000'000ull);
  EXPECT_EQ(f.statistics.chunk_count, f.chunk_count);
  EXPECT_EQ(f.statistics.metadata_count, 2u);
  EXPECT_GT(f.summary_start, 0u);
  EXPECT_GT(f.summary_offset_start, f.summary_start);
  if (have_python()) {
    EXPECT_EQ(run_checker(path), 0);
  }
  std::remove(path.c_str());
}

TEST(Mcap, StatisticsAndChunkCounts) {
  const Sample& s = sample();
  EXPECT_EQ(s.bytes_written, s.bytes.size());
  const McapFile f = parse_mcap(s.bytes.data(), s.bytes.size());
  const McapStatistics& st = f.statistics;
  EXPECT_EQ(st.message_count, 41u);
  EXPECT_EQ(st.schema_count, 2u);
  EXPECT_EQ(st.channel_count, 3u);
  EXPECT_EQ(st.attachment_count, 0u);
  EXPECT_EQ(st.metadata_count, 1u);
  EXPECT_EQ(st.message_start_time, 900u);
  EXPECT_EQ(st.message_end_time, 1195u);
  EXPECT_EQ(st.channel_message_counts, (std::map<std::uint16_t, std::uint64_t>{{1, 20}, {2, 20}, {3, 1}}));
  const auto chunks = of_op(s.bytes, 0x06);
  EXPECT_GT(chunks.size(), 2u);
  EXPECT_EQ(st.chunk_count, chunks.size());
  EXPECT_EQ(f.chunk_count, chunks.size());
  EXPECT_EQ(of_op(s.bytes, 0x08).size(), chunks.size());  // one Chunk Index each
  EXPECT_EQ(of_op(s.bytes, 0x0B).size(), 1u);
  EXPECT_EQ(of_op(s.bytes, 0x0D).size(), 1u);
  EXPECT_EQ(of_op(s.bytes, 0x0E).size(), 5u);  // schema, channel, statistics, chunk index, metadata index
  EXPECT_EQ(of_op(s.bytes, 0x0F).size(), 1u);
  // Each chunk is followed by one Message Index per channel with messages in it.
  const auto recs = scan(s.bytes);
  for (std::size_t i = 0; i < recs.size(); ++i) {
    if (recs[i].op == 0x06) {
      ASSERT_LT(i + 1, recs.size());
      EXPECT_EQ(recs[i + 1].op, 0x07);
    }
  }
  // The layout starts with magic + Header and ends with Footer + magic.
  EXPECT_EQ(recs.front().op, 0x01);
  EXPECT_EQ(recs.back().op, 0x02);
  EXPECT_EQ(recs.back().offset, footer_offset(s.bytes));
  EXPECT_TRUE(std::equal(std::begin(kMagic), std::end(kMagic), s.bytes.end() - 8));
}

TEST(Mcap, EmptyFileRoundTrip) {
  const std::string path = temp_path("empty");
  {
    McapWriter w(path, {});
    EXPECT_EQ(w.message_count(), 0u);
  }  // the destructor closes
  const McapFile f = read_mcap(path);
  EXPECT_EQ(f.library, "vsearch");
  EXPECT_EQ(f.profile, "");
  EXPECT_TRUE(f.schemas.empty());
  EXPECT_TRUE(f.channels.empty());
  EXPECT_TRUE(f.messages.empty());
  EXPECT_EQ(f.chunk_count, 0u);
  EXPECT_EQ(f.statistics.message_count, 0u);
  EXPECT_EQ(f.statistics.chunk_count, 0u);
  EXPECT_EQ(f.statistics.message_start_time, 0u);
  EXPECT_TRUE(f.statistics.channel_message_counts.empty());
  if (have_python()) {
    EXPECT_EQ(run_checker(path), 0);
  }
  std::remove(path.c_str());
}

TEST(Mcap, WriterRejectsUnknownIdsAndBadPaths) {
  const std::string path = temp_path("reject");
  {
    McapWriter w(path, {});
    EXPECT_THROW(w.write({1, 0, 0, 0, {}}), std::invalid_argument);
    EXPECT_THROW(w.add_channel(3, "t", "cdr", {}), std::invalid_argument);
    const auto c = w.add_channel(0, "t", "cdr", {});
    EXPECT_THROW(w.write({static_cast<std::uint16_t>(c + 1), 0, 0, 0, {}}), std::invalid_argument);
    w.write({c, 0, 0, 0, {}});
  }
  EXPECT_EQ(read_mcap(path).messages.size(), 1u);
  std::remove(path.c_str());
  EXPECT_THROW(McapWriter("/nonexistent-dir/x.mcap", {}), McapError);
  EXPECT_THROW(read_mcap("/nonexistent-dir/x.mcap"), McapError);
  if (std::ifstream("/dev/full")) {  // the buffered bytes cannot be written: close() says so
    McapWriter w("/dev/full", {});
    EXPECT_THROW(w.close(), McapError);
    EXPECT_NO_THROW(w.close());  // closed all the same
  }
}

// --- Corruptions ---

TEST(McapCorrupt, Truncated) {
  const Bytes& good = sample().bytes;
  auto cut = [&](std::size_t n) { return Bytes(good.begin(), good.begin() + n); };
  expect_error_at(cut(0), 0);
  expect_error_at(cut(5), 0);          // inside the magic
  expect_error_at(cut(12), 8);         // inside the Header's opcode + length
  expect_error_at(cut(8 + 9 + 3), 8);  // inside the Header's content
  const Rec chunk = of_op(good, 0x06).at(1);
  const std::string what = expect_error_at(cut(chunk.offset + 50), chunk.offset);  // inside a chunk
  EXPECT_NE(what.find("truncated record: opcode 0x06 length"), std::string::npos) << what;
  EXPECT_NE(what.find("runs past the end of the file (size " + std::to_string(chunk.offset + 50) + ")"),
            std::string::npos)
      << what;
  const Rec stats = of_op(good, 0x0B).at(0);
  expect_error_at(cut(stats.offset + 5), stats.offset);  // inside the summary
  expect_error_at(cut(stats.offset + 20), stats.offset);
  expect_error_at(cut(stats.offset), stats.offset);  // at a record boundary
  const std::size_t footer = footer_offset(good);
  expect_error_at(cut(footer + 10), footer);               // inside the Footer
  expect_error_at(cut(footer), footer);                    // no Footer
  expect_error_at(cut(good.size() - 8), good.size() - 8);  // no trailing magic
  expect_error_at(cut(good.size() - 1), good.size() - 8);  // missing the last magic byte
}

TEST(McapCorrupt, BadMagic) {
  Bytes b = sample().bytes;
  b[1] = 'X';
  expect_error_at(b, 0);
  b = sample().bytes;
  b.back() = 'X';
  expect_error_at(b, b.size() - 8);
  b = sample().bytes;
  b.push_back(0);
  expect_error_at(b, b.size() - 9);  // a byte after the trailing magic
}

TEST(McapCorrupt, FlippedMessageByteInChunk) {
  Bytes b = sample().bytes;
  const std::size_t at = find(b, "PAYLOAD-a-13-");
  b[at + 5] ^= 0x20;
  std::size_t chunk = 0;
  for (const Rec& r : of_op(b, 0x06)) {
    if (r.offset < at && at < r.offset + r.length) chunk = r.offset;
  }
  ASSERT_GT(chunk, 0u);
  const std::string what = expect_error_at(b, chunk);
  EXPECT_NE(what.find("chunk CRC mismatch"), std::string::npos) << what;
}

TEST(McapCorrupt, FlippedByteOutsideChunksBreaksDataCrc) {
  Bytes b = sample().bytes;
  b[find(b, "office")] ^= 1;  // inside the Metadata record
  const std::string what = expect_error_at(b, of_op(b, 0x0F).at(0).offset);
  EXPECT_NE(what.find("data section CRC mismatch"), std::string::npos) << what;
}

TEST(McapCorrupt, RecordLengthPastTheEnd) {
  const Bytes& good = sample().bytes;
  const Rec chunk = of_op(good, 0x06).at(0);
  Bytes b = good;
  set_le(b, chunk.offset + 1, b.size(), 8);
  std::string what = expect_error_at(b, chunk.offset);
  EXPECT_NE(what.find("runs past the end of the file (size " + std::to_string(b.size()) + ")"),
            std::string::npos);
  set_le(b, chunk.offset + 1, ~0ull, 8);  // no overflow
  expect_error_at(b, chunk.offset);
  // A string length inside a record that runs past that record: the field's offset.
  b = good;
  set_le(b, 8 + 9, 1000, 4);  // the Header's profile
  what = expect_error_at(b, 8 + 9);
  EXPECT_NE(what.find("runs past the end of the record"), std::string::npos) << what;
  // A record inside a chunk that runs past the chunk's records.
  b = good;
  const std::size_t inner = chunk.offset + 9 + 40;
  set_le(b, inner + 1, get_le(b, inner + 1, 8) + 1000, 8);
  fix_chunk_crc(b, chunk.offset);
  what = expect_error_at(b, inner);
  EXPECT_NE(what.find("chunk's records"), std::string::npos) << what;
}

TEST(McapCorrupt, SummaryOffsetToWrongOpcode) {
  const Bytes& good = sample().bytes;
  const auto offsets = of_op(good, 0x0E);
  ASSERT_GE(offsets.size(), 2u);
  Bytes b = good;  // the Schema group's offset, pointed at the Channel group
  set_le(b, offsets[0].offset + 9 + 1, get_le(b, offsets[1].offset + 9 + 1, 8), 8);
  zero_summary_crc(b);
  expect_error_at(b, offsets[0].offset);
  b = good;  // the Schema group's opcode said to be Channel
  b[offsets[0].offset + 9] = 0x04;
  zero_summary_crc(b);
  expect_error_at(b, offsets[0].offset);
  b = good;  // a group length that ends inside a record
  set_le(b, offsets[1].offset + 9 + 9, get_le(b, offsets[1].offset + 9 + 9, 8) - 1, 8);
  zero_summary_crc(b);
  expect_error_at(b, offsets[1].offset);
  b = good;  // without fixing the summary CRC: that is what is reported
  b[offsets[0].offset + 9] = 0x04;
  const std::string what = expect_error_at(b, footer_offset(b));
  EXPECT_NE(what.find("summary CRC mismatch"), std::string::npos) << what;
}

TEST(McapCorrupt, StatisticsWrong) {
  const Bytes& good = sample().bytes;
  const Rec stats = of_op(good, 0x0B).at(0);
  Bytes b = good;
  set_le(b, stats.offset + 9, 42, 8);  // message_count
  zero_summary_crc(b);
  std::string what = expect_error_at(b, stats.offset);
  EXPECT_NE(what.find("message_count"), std::string::npos) << what;
  b = good;
  set_le(b, stats.offset + 9 + 8 + 2 + 4 + 4 + 4, 99, 4);  // chunk_count
  zero_summary_crc(b);
  what = expect_error_at(b, stats.offset);
  EXPECT_NE(what.find("chunk_count"), std::string::npos) << what;
  b = good;  // the first channel_message_counts entry's count
  set_le(b, stats.offset + 9 + 46 + 2, 3, 8);
  zero_summary_crc(b);
  what = expect_error_at(b, stats.offset);
  EXPECT_NE(what.find("channel_message_counts[1]"), std::string::npos) << what;
}

TEST(McapCorrupt, ChunkIndexMismatch) {
  const Bytes& good = sample().bytes;
  const Rec index = of_op(good, 0x08).at(1);
  Bytes b = good;
  set_le(b, index.offset + 9 + 16, of_op(good, 0x06).at(0).offset, 8);  // chunk_start_offset
  zero_summary_crc(b);
  expect_error_at(b, index.offset);
  b = good;
  set_le(b, index.offset + 9, 1, 8);  // message_start_time
  zero_summary_crc(b);
  expect_error_at(b, index.offset);
}

TEST(McapCorrupt, MessageIndexMismatch) {
  Bytes b = sample().bytes;
  const Rec mi = of_op(b, 0x07).at(0);
  set_le(b, mi.offset + 9 + 2 + 4, 12345, 8);  // the first entry's log_time
  expect_error_at(b, mi.offset);
}

TEST(McapCorrupt, UnsupportedCompression) {
  Bytes b;
  b = magic() + header_rec() + channel_rec(1, "t");
  const std::size_t chunk_at = b.size();
  Bytes c;
  for (int i = 0; i < 3; ++i) put(c, 0, 8);
  put(c, 0, 4);
  put_str(c, "zstd");
  put(c, 0, 8);
  b = b + record(0x06, c) + tail();
  const std::string what = expect_error_at(b, chunk_at);
  EXPECT_NE(what.find("\"zstd\""), std::string::npos) << what;
}

TEST(McapCorrupt, UnknownOpcodesAreSkipped) {
  const Bytes inner = channel_rec(1, "t") + record(0x99, payload("inner")) + message_rec(1, 3, "in chunk");
  const Bytes b = magic() + header_rec() + record(0x80, payload("xyz")) + record(0x10, {}) +
                  chunk_rec(inner, 3, 3) + record(0xFF, payload("more")) + message_rec(1, 9, "outside") +
                  tail();
  const McapFile f = parse_mcap(b.data(), b.size());
  ASSERT_EQ(f.messages.size(), 2u);
  EXPECT_EQ(f.messages[0].data, payload("in chunk"));
  EXPECT_EQ(f.messages[1].data, payload("outside"));
  EXPECT_EQ(f.statistics.message_count, 2u);  // no Statistics record: counted from the data
  EXPECT_EQ(f.summary_start, 0u);
  if (have_python()) {
    const std::string path = temp_path("unknown_ops");
    save(path, b);
    EXPECT_EQ(run_checker(path), 0);
    std::remove(path.c_str());
  }
}

TEST(McapCorrupt, MessageOnUnknownChannel) {
  // Outside a chunk.
  Bytes b = magic() + header_rec() + channel_rec(1, "t");
  const std::size_t at = b.size();
  b = b + message_rec(2, 5, "x") + tail();
  std::string what = expect_error_at(b, at);
  EXPECT_NE(what.find("unknown channel 2"), std::string::npos) << what;
  // Inside a chunk written by McapWriter (chunk CRC fixed up): the inner Message record's offset.
  b = sample().bytes;
  const std::size_t msg = find(b, "PAYLOAD-r-7") - 9 - 22;
  ASSERT_EQ(b[msg], 0x05);
  set_le(b, msg + 9, 99, 2);
  for (const Rec& r : of_op(b, 0x06)) {
    if (r.offset < msg && msg < r.offset + r.length) fix_chunk_crc(b, r.offset);
  }
  what = expect_error_at(b, msg);
  EXPECT_NE(what.find("unknown channel 99"), std::string::npos) << what;
  // A Channel on an unknown schema.
  Bytes c;
  put(c, 1, 2);
  put(c, 4, 2);
  put_str(c, "t");
  put_str(c, "cdr");
  put(c, 0, 4);
  b = magic() + header_rec() + record(0x04, c) + tail();
  expect_error_at(b, 8 + header_rec().size());
}

TEST(McapCorrupt, FieldsMustFillTheRecord) {
  // A Data End record with a byte too many.
  Bytes d;
  put(d, 0, 5);
  Bytes f;
  put(f, 0, 20);
  const Bytes b = magic() + header_rec() + record(0x0F, d) + record(0x02, f) + magic();
  const std::string what = expect_error_at(b, 8 + header_rec().size() + 9 + 4);
  EXPECT_NE(what.find("after its last field"), std::string::npos) << what;
  // Strings must be UTF-8: the error is at the string's length prefix.
  Bytes h;
  put_str(h, "");
  put_str(h, "\xff");
  const Bytes u = magic() + record(0x01, h) + tail();
  const std::string bad = expect_error_at(u, 8 + 9 + 4);
  EXPECT_NE(bad.find("UTF-8"), std::string::npos) << bad;
}

TEST(McapCheckPy, AcceptsWrittenFileRejectsCorrupted) {
  if (!have_python()) GTEST_SKIP() << "no python3";
  const std::string path = temp_path("py");
  save(path, sample().bytes);
  EXPECT_EQ(run_checker(path), 0);
  Bytes b = sample().bytes;
  b[find(b, "PAYLOAD-a-13-") + 5] ^= 0x20;
  save(path, b);
  EXPECT_NE(run_checker(path), 0);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace vsearch::record
