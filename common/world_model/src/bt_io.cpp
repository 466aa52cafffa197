// .bt (OctoMap binary) I/O with validation: OctoMap's own reader trusts its input (a truncated
// stream leaves a partial tree, garbage can recurse without bound), so the header is parsed and
// the node structure walked here first; only a stream that checks out goes to readBinaryData.
#include "vsearch/world_model/occupancy_map.hpp"

#include <cmath>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace vsearch::world {

namespace {

const char* const kBinaryHeader = "# Octomap OcTree binary file";

std::string printable(const std::string& s, std::size_t max_len = 40) {
  std::string out;
  for (char c : s.substr(0, max_len)) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 32 && u < 127) {
      out += c;
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", u);
      out += buf;
    }
  }
  if (s.size() > max_len) out += "...";
  return out;
}

// Copies one node's bytes (and its children's, recursively) from in to out; counts nodes.
// Returns false when the stream ends first.
struct DataWalker {
  std::istream& in;
  std::string& out;
  std::size_t nodes = 0;  // nodes seen so far (the root included)

  bool node(int depth) {
    char b[2];
    if (!in.read(b, 2)) return false;
    out.append(b, 2);
    int with_children = 0;
    for (int i = 0; i < 8; ++i) {
      const unsigned bits = (static_cast<unsigned char>(b[i / 4]) >> (2 * (i % 4))) & 3u;
      if (bits != 0) ++nodes;
      if (bits == 3) ++with_children;
    }
    if (with_children > 0 && depth + 1 >= 16)
      throw MapFormatError("corrupt .bt: tree deeper than 16 levels");
    if (b[0] == 0 && b[1] == 0)
      throw MapFormatError("corrupt .bt: an inner node without children");
    for (int i = 0; i < 8; ++i) {
      const unsigned bits = (static_cast<unsigned char>(b[i / 4]) >> (2 * (i % 4))) & 3u;
      if (bits == 3 && !node(depth + 1)) return false;
    }
    return true;
  }
};

// The same for .ot data: each node is its float log-odds and a byte of child flags. OctoMap's
// own reader recurses without limit on a truncated or corrupt stream, so it only ever sees
// data that this walk has checked.
struct OtDataWalker {
  std::istream& in;
  std::string& out;
  std::size_t nodes = 0;

  bool node(int depth) {
    char b[5];
    if (!in.read(b, 5)) return false;
    out.append(b, 5);
    ++nodes;
    float value;
    std::memcpy(&value, b, sizeof value);
    if (!std::isfinite(value)) throw MapFormatError("corrupt .ot: a node's log-odds is not finite");
    const auto children = static_cast<unsigned char>(b[4]);
    if (children != 0 && depth + 1 > 16) throw MapFormatError("corrupt .ot: tree deeper than 16 levels");
    for (int i = 0; i < 8; ++i)
      if (((children >> i) & 1u) && !node(depth + 1)) return false;
    return true;
  }
};

// The text header shared by .bt and .ot streams, validated: first line, id, size, res, data.
struct StreamHeader {
  unsigned long long size = 0;
  double res = 0.0;
};

StreamHeader read_header(std::istream& in, const char* first_line, const char* kind, const char* stream_name) {
  const std::string k(kind), stream = std::string("not an OctoMap ") + stream_name + " stream";
  std::string line;
  if (!std::getline(in, line)) throw MapFormatError(stream + ": empty");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line.compare(0, std::string(first_line).size(), first_line) != 0)
    throw MapFormatError(stream + ": header '" + printable(line) + "'");

  std::string id;
  bool have_size = false, have_res = false, have_data = false;
  StreamHeader h;
  std::string res_text;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string token;
    ls >> token;
    if (token == "data") {
      have_data = true;
      break;
    } else if (token == "id") {
      ls >> id;
    } else if (token == "size") {
      std::string v;
      ls >> v;
      char* end = nullptr;
      h.size = std::strtoull(v.c_str(), &end, 10);
      if (v.empty() || *end != '\0' || v[0] == '-')
        throw MapFormatError("corrupt " + k + " header: size '" + printable(v) + "'");
      have_size = true;
    } else if (token == "res") {
      ls >> res_text;
      char* end = nullptr;
      h.res = std::strtod(res_text.c_str(), &end);
      if (res_text.empty() || *end != '\0')
        throw MapFormatError("corrupt " + k + " header: resolution '" + printable(res_text) + "'");
      have_res = true;
    }
    // other keywords: skipped, as OctoMap does
  }
  if (!have_data) throw MapFormatError("truncated " + k + ": header without a 'data' line");
  if (id.empty()) throw MapFormatError("corrupt " + k + " header: no id line");
  if (id != "OcTree") throw MapFormatError("unsupported " + k + " tree type '" + printable(id) + "' (want OcTree)");
  if (!have_res) throw MapFormatError("corrupt " + k + " header: no res line");
  if (!std::isfinite(h.res) || h.res <= 0.0) throw MapFormatError("resolution " + printable(res_text));
  if (!have_size) throw MapFormatError("corrupt " + k + " header: no size line");
  return h;
}

// Writes to path.tmp, then renames: a reader never sees a half-written file.
template <typename WriteFn>
void save_atomically(const std::string& path, WriteFn write) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write map file " + tmp);
    write(out);
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw std::runtime_error("writing map file " + tmp + " failed");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error("cannot rename " + tmp + " to " + path);
  }
}

const char* const kFullHeader = "# Octomap OcTree file";

// Opens path and reads it with read; format errors name the path.
template <typename ReadFn>
OccupancyMap read_file(const std::string& path, ReadFn read) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open map file " + path);
  try {
    return read(in);
  } catch (const MapFormatError& e) {
    throw MapFormatError(path + ": " + e.what());
  }
}

}  // namespace

OccupancyMap OccupancyMap::read_bt(std::istream& in) { return read_bt(in, MapParams{}); }

OccupancyMap OccupancyMap::read_bt(std::istream& in, const MapParams& params) {
  const StreamHeader h = read_header(in, kBinaryHeader, ".bt", "binary");
  const unsigned long long size = h.size;
  const double res = h.res;

  std::string data;
  std::size_t nodes = 0;
  if (size > 0) {
    DataWalker w{in, data};
    w.nodes = 1;
    if (!w.node(0)) {
      std::ostringstream msg;
      msg << "truncated .bt: expected " << size << " nodes, read " << w.nodes
          << " (stream ended inside the node data)";
      throw MapFormatError(msg.str());
    }
    nodes = w.nodes;
    if (nodes != size) {
      std::ostringstream msg;
      msg << "corrupt .bt: expected " << size << " nodes, read " << nodes;
      throw MapFormatError(msg.str());
    }
  }

  MapParams p = params;
  p.resolution = res;
  OccupancyMap map(p);
  if (size > 0) {
    std::istringstream ds(data);
    map.tree_->readBinaryData(ds);
    if (map.tree_->size() != nodes) {
      std::ostringstream msg;
      msg << "corrupt .bt: expected " << size << " nodes, OctoMap built " << map.tree_->size();
      throw MapFormatError(msg.str());
    }
  }
  return map;
}

OccupancyMap OccupancyMap::load_bt(const std::string& path) {
  return read_file(path, [&](std::istream& in) { return read_bt(in); });
}

OccupancyMap OccupancyMap::from_bt_bytes(const std::string& bytes) {
  std::istringstream in(bytes);
  return read_bt(in);
}

void OccupancyMap::write_bt(std::ostream& out) const {
  if (!tree_->writeBinaryConst(out) || !out)
    throw std::runtime_error("write_bt: writing the OctoMap stream failed");
}

void OccupancyMap::save_bt(const std::string& path) const {
  save_atomically(path, [&](std::ostream& out) { write_bt(out); });
}

std::string OccupancyMap::to_bt_bytes() const {
  std::ostringstream out(std::ios::binary);
  write_bt(out);
  return out.str();
}

// .ot: OctoMap's full format, every node's log-odds as a float (exact round trip).
OccupancyMap OccupancyMap::read_ot(std::istream& in, const MapParams& params) {
  const StreamHeader h = read_header(in, kFullHeader, ".ot", ".ot");
  MapParams p = params;
  p.resolution = h.res;
  OccupancyMap map(p);
  if (h.size > 0) {
    std::string data;
    OtDataWalker w{in, data};
    const bool whole = w.node(0);
    if (!whole || w.nodes != h.size) {
      std::ostringstream msg;
      msg << (whole ? "corrupt" : "truncated") << " .ot: expected " << h.size << " nodes, read " << w.nodes;
      throw MapFormatError(msg.str());
    }
    std::istringstream ds(data);
    map.tree_->readData(ds);
  }
  return map;
}

OccupancyMap OccupancyMap::load_ot(const std::string& path, const MapParams& params) {
  return read_file(path, [&](std::istream& in) { return read_ot(in, params); });
}

void OccupancyMap::write_ot(std::ostream& out) const {
  if (!tree_->write(out) || !out) throw std::runtime_error("write_ot: writing the OctoMap stream failed");
}

void OccupancyMap::save_ot(const std::string& path) const {
  save_atomically(path, [&](std::ostream& out) { write_ot(out); });
}

OccupancyMap OccupancyMap::load(const std::string& path, const MapParams& params) {
  const bool ot = path.size() >= 3 && path.compare(path.size() - 3, 3, ".ot") == 0;
  if (ot) return load_ot(path, params);
  return read_file(path, [&](std::istream& in) { return read_bt(in, params); });
}

void OccupancyMap::save(const std::string& path) const {
  const bool ot = path.size() >= 3 && path.compare(path.size() - 3, 3, ".ot") == 0;
  if (ot) save_ot(path);
  else save_bt(path);
}

}  // namespace vsearch::world
