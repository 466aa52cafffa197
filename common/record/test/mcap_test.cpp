// Unit tests of the MCAP writer and checked reader: round trips (uncompressed and zstd chunks),
// statistics, and byte-level corruptions, each expected to fail with McapError at the offset of
// the broken record. Files are also run through tools/record/mcap_check.py.
#include "vsearch/record/mcap.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <utility>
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

// A small file: 2 schemas, 3 channels, 40 messages in several chunks, one metadata record; chunks
// with the given compression.
struct Sample {
  Bytes bytes;
  std::uint64_t bytes_written = 0;
};
Sample make_sample(const std::string& compression) {
  const std::string path = temp_path("sample" + compression);
  Sample out;
  {
    McapWriter::Options o;
    o.chunk_size = 300;
    o.compression = compression;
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
}
const Sample& sample() {
  static const Sample s = make_sample("");
  return s;
}
const Sample& zstd_sample() {
  static const Sample s = make_sample("zstd");
  return s;
}

// The Python that runs mcap_check.py: Debian's /usr/bin/python3 where there is one (it has the
// python3-zstandard package that zstd chunks need, which a pyenv python3 first on PATH may lack),
// else python3 from PATH.
const std::string& python() {
  static const std::string p = ::access("/usr/bin/python3", X_OK) == 0 ? "/usr/bin/python3" : "python3";
  return p;
}

// tools/setup.sh installs python3 and python3-zstandard: without them these checks fail.
const char* const kNoPython = "no python3 (with the zstandard module): run tools/setup.sh";

bool have_python() {
  static const bool have = std::system(("command -v " + python() + " >/dev/null 2>&1").c_str()) == 0;
  return have;
}

int run_checker(const std::string& path) {
  const std::string cmd =
      python() + " " VSEARCH_SOURCE_DIR "/tools/record/mcap_check.py " + path + " >/dev/null 2>&1";
  return std::system(cmd.c_str());
}

// Runs mcap_check.py on path: (exit status, stdout and stderr).
std::pair<int, std::string> checker_output(const std::string& path) {
  const std::string cmd = python() + " " VSEARCH_SOURCE_DIR "/tools/record/mcap_check.py " + path + " 2>&1";
  std::FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return {-1, "popen failed"};
  std::string text;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) text.append(buf, n);
  const int status = ::pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text};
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
// A Chunk with compression "zstd" holding records compressed whole (one frame); uncompressed_size
// and the CRC are of records.
Bytes zstd_chunk_rec(const Bytes& records, std::uint64_t start, std::uint64_t end) {
  Bytes z(ZSTD_compressBound(records.size()));
  const std::size_t n = ZSTD_compress(z.data(), z.size(), records.data(), records.size(), 3);
  EXPECT_FALSE(ZSTD_isError(n));
  z.resize(n);
  Bytes c;
  put(c, start, 8);
  put(c, end, 8);
  put(c, records.size(), 8);
  put(c, ::crc32(0, records.data(), static_cast<uInt>(records.size())), 4);
  put_str(c, "zstd");
  put(c, z.size(), 8);
  return record(0x06, c + z);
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
  {  // the independent checker too
    ASSERT_TRUE(have_python()) << kNoPython;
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
  {  // the independent checker too
    ASSERT_TRUE(have_python()) << kNoPython;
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

// --- zstd chunks ---

// What write_compressible() wrote.
struct Written {
  std::vector<McapMessage> messages;
  double seconds = 0;            // to open, write and close the file
  std::uint64_t data_bytes = 0;  // message payload bytes
};

// Writes path with options o: 2 channels with a schema and one without, 400 compressible text-like
// messages with out-of-order log times, one incompressible 64 KiB message, one 3 MB "depth image"
// (smooth 16-bit values with a little noise), two metadata records. The same content each call.
Written write_compressible(const std::string& path, const McapWriter::Options& o) {
  Written out;
  std::mt19937 rng(11);
  const auto t0 = std::chrono::steady_clock::now();
  McapWriter w(path, o);
  const auto s1 = w.add_schema("vsearch::msg::RobotState", "omgidl", "struct RobotState { double x; };");
  const auto c1 = w.add_channel(s1, "robot/state", "cdr", {{"qos_profile", "state"}});
  const auto c2 = w.add_channel(0, "log", "json", {});
  const auto c3 = w.add_channel(s1, "robot/other", "cdr", {});
  auto write = [&](McapMessage m) {
    out.data_bytes += m.data.size();
    w.write(m);
    out.messages.push_back(std::move(m));
  };
  const std::uint64_t base = 1'700'000'000'000'000'000ull;
  for (std::uint32_t i = 0; i < 400; ++i) {
    const std::uint16_t c = i % 3 == 0 ? c1 : i % 3 == 1 ? c2 : c3;
    const std::uint64_t t = base + rng() % 1'000'000'000;  // out of order
    std::string text;
    for (std::uint32_t k = 0; k < 4 + rng() % 20; ++k) {
      text += "{\"robot\":\"r1\",\"seq\":" + std::to_string(i) + ",\"x\":" + std::to_string(rng() % 1000) +
              ",\"state\":\"NAVIGATING\"}";
    }
    write({c, i, t, t + 1, payload(text)});
    if (i == 100) {
      Bytes noise(64 << 10);
      for (auto& x : noise) x = static_cast<std::uint8_t>(rng());
      write({c3, 1000, base + 5, base + 5, noise});
    }
    if (i == 200) {
      Bytes depth(3 << 20);  // 1024 x 1536 little-endian uint16
      for (std::size_t k = 0; k < depth.size() / 2; ++k) {
        const std::size_t x = k % 1024, y = k / 1024;
        const auto v = static_cast<std::uint16_t>(1000 + x / 4 + y / 8 + rng() % 4);
        depth[2 * k] = static_cast<std::uint8_t>(v);
        depth[2 * k + 1] = static_cast<std::uint8_t>(v >> 8);
      }
      write({c1, 2000, base + 2'000'000'000, base, depth});  // the latest log time
      w.add_metadata({"mission", {{"robot", "r1"}}});
    }
  }
  write({c2, 3000, base - 7, base, payload("earliest")});
  w.add_metadata({"end", {}});
  w.close();
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

// The Chunk records of b: (offset, compression, uncompressed_size, stored records length).
struct ChunkFields {
  std::size_t offset;
  std::string compression;
  std::uint64_t uncompressed_size, stored_size;
};
std::vector<ChunkFields> chunk_fields(const Bytes& b) {
  std::vector<ChunkFields> out;
  for (const Rec& r : of_op(b, 0x06)) {
    const std::size_t content = r.offset + 9;
    const std::size_t n = get_le(b, content + 28, 4);
    out.push_back({r.offset, std::string(b.begin() + content + 32, b.begin() + content + 32 + n),
                   get_le(b, content + 16, 8), get_le(b, content + 32 + n, 8)});
  }
  return out;
}

TEST(McapZstd, RoundTripWithBothReaders) {
  const std::string plain_path = temp_path("zstd_plain"), zstd_path = temp_path("zstd");
  McapWriter::Options o;
  o.chunk_size = 32 << 10;
  const Written plain = write_compressible(plain_path, o);
  o.compression = "zstd";
  const Written zstd = write_compressible(zstd_path, o);
  const Bytes plain_file = load(plain_path), zstd_file = load(zstd_path);

  // The chunks are zstd, several, each smaller than its records; the Chunk Indexes say so too.
  const auto chunks = chunk_fields(zstd_file);
  EXPECT_GE(chunks.size(), 5u);
  EXPECT_EQ(chunks.size(), chunk_fields(plain_file).size());
  for (const ChunkFields& c : chunks) {
    EXPECT_EQ(c.compression, "zstd") << c.offset;
    EXPECT_LT(c.stored_size, c.uncompressed_size) << c.offset;
  }
  const auto indexes = of_op(zstd_file, 0x08);
  ASSERT_EQ(indexes.size(), chunks.size());
  for (std::size_t i = 0; i < indexes.size(); ++i) {
    const std::size_t content = indexes[i].offset + 9;
    ASSERT_EQ(get_le(zstd_file, content + 16, 8), chunks[i].offset);
    const std::size_t after_map = content + 32 + 4 + get_le(zstd_file, content + 32, 4) + 8;
    ASSERT_EQ(get_le(zstd_file, after_map, 4), 4u);
    EXPECT_EQ(std::string(zstd_file.begin() + after_map + 4, zstd_file.begin() + after_map + 8), "zstd");
    EXPECT_EQ(get_le(zstd_file, after_map + 8, 8), chunks[i].stored_size);         // compressed_size
    EXPECT_EQ(get_le(zstd_file, after_map + 16, 8), chunks[i].uncompressed_size);  // uncompressed_size
  }
  EXPECT_LT(zstd_file.size() * 2, plain_file.size());
  std::printf(
      "[ zstd     ] %zu messages, %.1f MB of payload: uncompressed %zu bytes in %.3f s, zstd level %d %zu "
      "bytes (ratio %.2f) in %.3f s (%.0f MB/s of payload)\n",
      zstd.messages.size(), zstd.data_bytes / 1e6, plain_file.size(), plain.seconds, o.compression_level,
      zstd_file.size(), static_cast<double>(plain_file.size()) / zstd_file.size(), zstd.seconds,
      zstd.data_bytes / 1e6 / zstd.seconds);

  // The C++ reader: the same content as the uncompressed file, message for message.
  const McapFile f = read_mcap(zstd_path), g = read_mcap(plain_path);
  ASSERT_EQ(f.messages.size(), zstd.messages.size());
  for (std::size_t i = 0; i < f.messages.size(); ++i) {
    EXPECT_EQ(f.messages[i].channel_id, zstd.messages[i].channel_id) << i;
    EXPECT_EQ(f.messages[i].sequence, zstd.messages[i].sequence) << i;
    EXPECT_EQ(f.messages[i].log_time, zstd.messages[i].log_time) << i;
    EXPECT_EQ(f.messages[i].publish_time, zstd.messages[i].publish_time) << i;
    EXPECT_EQ(f.messages[i].data, zstd.messages[i].data) << i;
  }
  EXPECT_EQ(f.messages.size(), g.messages.size());
  EXPECT_EQ(f.schemas.size(), 1u);
  EXPECT_EQ(f.channels.size(), 3u);
  EXPECT_EQ(f.metadata.size(), 2u);
  EXPECT_EQ(f.chunk_count, chunks.size());
  EXPECT_EQ(f.statistics.chunk_count, chunks.size());
  EXPECT_EQ(f.statistics.message_count, g.statistics.message_count);
  EXPECT_EQ(f.statistics.message_start_time, 1'700'000'000'000'000'000ull - 7);
  EXPECT_EQ(f.statistics.message_end_time, 1'700'000'002'000'000'000ull);
  EXPECT_EQ(f.statistics.channel_message_counts, g.statistics.channel_message_counts);

  // The Python checker.
  {  // the independent checker too
    ASSERT_TRUE(have_python()) << kNoPython;
    for (const std::string& path : {zstd_path, plain_path}) {
      const auto [rc, text] = checker_output(path);
      EXPECT_EQ(rc, 0) << path << ": " << text;
      EXPECT_NE(text.find("\"messages\": " + std::to_string(zstd.messages.size())), std::string::npos)
          << text;
    }
  }
  std::remove(plain_path.c_str());
  std::remove(zstd_path.c_str());
}

TEST(McapZstd, SampleReadsAsTheUncompressedOne) {
  const Sample& z = zstd_sample();
  EXPECT_EQ(z.bytes_written, z.bytes.size());
  const McapFile f = parse_mcap(z.bytes.data(), z.bytes.size());
  const McapFile g = parse_mcap(sample().bytes.data(), sample().bytes.size());
  ASSERT_EQ(f.messages.size(), g.messages.size());
  for (std::size_t i = 0; i < f.messages.size(); ++i) EXPECT_EQ(f.messages[i].data, g.messages[i].data) << i;
  EXPECT_EQ(f.chunk_count, g.chunk_count);
  EXPECT_EQ(f.statistics.channel_message_counts, g.statistics.channel_message_counts);
  for (const ChunkFields& c : chunk_fields(z.bytes)) EXPECT_EQ(c.compression, "zstd");
}

// A byte flipped inside a chunk's zstd data: the chunk is refused at its offset (the data does
// not decompress, or decompresses to other bytes than the CRC or the size says).
TEST(McapZstd, FlippedByteInCompressedData) {
  const Bytes& good = zstd_sample().bytes;
  const ChunkFields chunk = chunk_fields(good).at(1);
  const std::size_t data_at = chunk.offset + 9 + 32 + 4 + 8;  // after "zstd" and the length
  ASSERT_GT(chunk.stored_size, 24u);
  Bytes b;
  for (const std::size_t k : {chunk.stored_size / 2, chunk.stored_size / 3, chunk.stored_size - 4,
                              std::size_t{10}, std::size_t{0}}) {
    b = good;
    b[data_at + k] ^= 0x10;
    const std::string what = expect_error_at(b, chunk.offset);
    EXPECT_TRUE(what.find("chunk zstd data does not decompress: ") != std::string::npos ||
                what.find("chunk CRC mismatch") != std::string::npos ||
                what.find("uncompressed_size") != std::string::npos)
        << k << ": " << what;
  }
  {  // the independent checker too
    ASSERT_TRUE(have_python()) << kNoPython;
    const std::string path = temp_path("zstd_flipped");
    save(path, b);
    const auto [rc, text] = checker_output(path);
    EXPECT_EQ(rc, 1) << text;
    EXPECT_NE(text.find("at offset " + std::to_string(chunk.offset)), std::string::npos) << text;
    b = good;
    b[data_at + chunk.stored_size / 2] ^= 0x10;
    save(path, b);
    EXPECT_EQ(run_checker(path), 1 << 8);  // exit status 1 (std::system gives the wait status)
    std::remove(path.c_str());
  }
}

TEST(McapZstd, WrongUncompressedSize) {
  const Bytes& good = zstd_sample().bytes;
  const ChunkFields chunk = chunk_fields(good).at(2);
  const std::size_t field = chunk.offset + 9 + 16;
  const std::string path = temp_path("zstd_usize");
  // 1 GiB: what a fuzzer's file declared (the reader allocated it before decompressing).
  for (const std::uint64_t wrong : {chunk.uncompressed_size + 1, chunk.uncompressed_size - 1, std::uint64_t{0},
                                    std::uint64_t{1} << 30, (std::uint64_t{256} << 20) + 1, ~std::uint64_t{0},
                                    32768 * chunk.stored_size + (std::uint64_t{128} << 10) + 1}) {
    Bytes b = good;
    set_le(b, field, wrong, 8);
    const std::string what = expect_error_at(b, chunk.offset);
    EXPECT_NE(what.find("uncompressed_size " + std::to_string(wrong)), std::string::npos) << what;
    if (wrong > (std::uint64_t{256} << 20)) {
      EXPECT_NE(what.find("256 MiB"), std::string::npos) << what;
    } else if (wrong > 32768 * chunk.stored_size + (std::uint64_t{128} << 10)) {
      EXPECT_NE(what.find("zstd data can hold"), std::string::npos) << what;
    }
    {  // the independent checker too
      ASSERT_TRUE(have_python()) << kNoPython;
      save(path, b);
      const auto [rc, text] = checker_output(path);
      EXPECT_EQ(rc, 1) << text;
      EXPECT_NE(text.find("uncompressed_size " + std::to_string(wrong)), std::string::npos) << text;
      EXPECT_NE(text.find("at offset " + std::to_string(chunk.offset)), std::string::npos) << text;
    }
  }
  std::remove(path.c_str());
}

// Hand-built zstd chunks: an empty one, one of two frames, and a fault inside the decompressed
// records (reported at the chunk, naming the offset within its records).
TEST(McapZstd, HandBuiltChunks) {
  const Bytes records = channel_rec(1, "t") + message_rec(1, 3, "in chunk") + message_rec(1, 4, "second");
  Bytes two_frames;
  for (const auto& part :
       {Bytes(records.begin(), records.begin() + 20), Bytes(records.begin() + 20, records.end())}) {
    Bytes z(ZSTD_compressBound(part.size()));
    z.resize(ZSTD_compress(z.data(), z.size(), part.data(), part.size(), 1));
    two_frames = two_frames + z;
  }
  Bytes c;
  put(c, 3, 8);
  put(c, 4, 8);
  put(c, records.size(), 8);
  put(c, ::crc32(0, records.data(), static_cast<uInt>(records.size())), 4);
  put_str(c, "zstd");
  put(c, two_frames.size(), 8);
  const Bytes b = magic() + header_rec() + zstd_chunk_rec({}, 0, 0) + record(0x06, c + two_frames) + tail();
  const McapFile f = parse_mcap(b.data(), b.size());
  ASSERT_EQ(f.messages.size(), 2u);
  EXPECT_EQ(f.messages[1].data, payload("second"));
  EXPECT_EQ(f.chunk_count, 2u);
  const std::string path = temp_path("zstd_hand");
  {  // the independent checker too
    ASSERT_TRUE(have_python()) << kNoPython;
    save(path, b);
    const auto [rc, text] = checker_output(path);
    EXPECT_EQ(rc, 0) << text;
  }

  const Bytes head = magic() + header_rec();
  const Bytes inner = channel_rec(1, "t") + message_rec(2, 5, "x");
  const Bytes bad = head + zstd_chunk_rec(inner, 5, 5) + tail();
  const std::string what = expect_error_at(bad, head.size());
  EXPECT_NE(what.find("unknown channel 2 (at offset " + std::to_string(channel_rec(1, "t").size()) +
                      " of the zstd chunk's decompressed records)"),
            std::string::npos)
      << what;
  {  // the independent checker too
    ASSERT_TRUE(have_python()) << kNoPython;
    save(path, bad);
    const auto [rc, text] = checker_output(path);
    EXPECT_EQ(rc, 1) << text;
    EXPECT_NE(text.find("unknown channel 2"), std::string::npos) << text;
    EXPECT_NE(text.find("at offset " + std::to_string(head.size())), std::string::npos) << text;
  }
  std::remove(path.c_str());
}

TEST(McapZstd, WriterOptions) {
  const std::string path = temp_path("zstd_options");
  std::remove(path.c_str());
  McapWriter::Options o;
  o.compression = "bogus";
  try {
    McapWriter w(path, o);
    ADD_FAILURE() << "no std::invalid_argument for compression \"bogus\"";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("\"bogus\""), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::ifstream(path).good());  // not created
  o.compression = "zstd";
  o.compression_level = ZSTD_maxCLevel() + 1;
  EXPECT_THROW(McapWriter(path, o), std::invalid_argument);
  for (const int level : {-5, 0, 19}) {  // negative: zstd's fast levels; 0: its default
    o.compression_level = level;
    {
      McapWriter w(path, o);
      const auto ch = w.add_channel(0, "t", "cdr", {});
      w.write({ch, 0, 1, 1, payload("hello hello hello hello")});
    }
    EXPECT_EQ(read_mcap(path).messages.at(0).data, payload("hello hello hello hello")) << level;
  }
  std::remove(path.c_str());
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
  put_str(c, "lz4x");
  put(c, 0, 8);
  b = b + record(0x06, c) + tail();
  const std::string what = expect_error_at(b, chunk_at);
  EXPECT_NE(what.find("\"lz4x\""), std::string::npos) << what;
  {  // the independent checker too
    ASSERT_TRUE(have_python()) << kNoPython;
    const std::string path = temp_path("lz4x");
    save(path, b);
    const auto [rc, text] = checker_output(path);
    EXPECT_EQ(rc, 1) << text;
    EXPECT_NE(text.find("'lz4x'"), std::string::npos) << text;
    EXPECT_NE(text.find("at offset " + std::to_string(chunk_at)), std::string::npos) << text;
    std::remove(path.c_str());
  }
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
  {  // the independent checker too
    ASSERT_TRUE(have_python()) << kNoPython;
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
  ASSERT_TRUE(have_python()) << kNoPython;
  const std::string path = temp_path("py");
  save(path, sample().bytes);
  EXPECT_EQ(run_checker(path), 0);
  Bytes b = sample().bytes;
  b[find(b, "PAYLOAD-a-13-") + 5] ^= 0x20;
  save(path, b);
  EXPECT_NE(run_checker(path), 0);
  std::remove(path.c_str());
}

// A recorder killed mid-file (kill -9) leaves magic, Header and the chunks written so far, the
// last perhaps cut: the strict reader refuses every such prefix, recover_mcap reads each one up
// to its last whole record: always a prefix of the messages, growing with the prefix, all of
// them once the data section is whole; plain and zstd chunks.
TEST(Mcap, AFileCutAnywhereIsRecoveredUpToItsLastWholeChunk) {
  for (const std::string compression : {"", "zstd"}) {
    const std::string path = temp_path("cut" + compression);
    McapWriter::Options o;
    o.chunk_size = 300;
    o.compression = compression;
    {
      McapWriter w(path, o);
      const auto s = w.add_schema("S", "omgidl", "struct S { long x; };");
      const auto c = w.add_channel(s, "t", "cdr", {});
      for (std::uint32_t i = 0; i < 60; ++i) w.write({c, i, 1000 + i, 1000 + i, payload("message-" + std::to_string(i) + "-padding")});
      w.add_metadata({"vsearch.mission", {{"k", "v"}}});
    }
    std::ifstream in(path, std::ios::binary);
    const Bytes bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const McapFile whole = parse_mcap(bytes.data(), bytes.size());
    ASSERT_EQ(whole.messages.size(), 60u);
    ASSERT_GT(whole.chunk_count, 5u) << compression;
    std::size_t last = 0, cuts = 0;
    for (std::size_t n = 40; n < bytes.size(); n += 7) {  // from just after magic and Header
      EXPECT_THROW(parse_mcap(bytes.data(), n), McapError) << n;
      const McapFile r = recover_mcap(bytes.data(), n);
      EXPECT_TRUE(r.recovered);
      EXPECT_LE(r.recovered_bytes, n);
      ASSERT_LE(r.messages.size(), 60u);
      EXPECT_GE(r.messages.size(), last) << n;  // more file, never fewer messages
      for (std::size_t i = 0; i < r.messages.size(); ++i) ASSERT_EQ(r.messages[i].data, whole.messages[i].data) << n;
      EXPECT_EQ(r.statistics.message_count, r.messages.size());
      last = r.messages.size();
      if (r.messages.size() > 0 && r.messages.size() < 60) ++cuts;
    }
    EXPECT_EQ(last, 60u) << "the whole data section is recovered whole";
    EXPECT_GT(cuts, 10u);
    EXPECT_EQ(recover_mcap(bytes.data(), bytes.size()).messages.size(), 60u);  // a whole file reads as well
    EXPECT_THROW(recover_mcap(bytes.data(), 5), McapError);                     // no magic: nothing to recover
    std::remove(path.c_str());
  }
}

}  // namespace
}  // namespace vsearch::record
