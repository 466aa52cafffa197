// ConfigReader and JSON file loading (see config.hpp).
#include "vsearch/core/config.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace vsearch::core {

ConfigReader::ConfigReader(const nlohmann::json& j, std::string context)
    : j_(j), context_(std::move(context)) {
  if (!j_.is_object()) throw ConfigError(context_ + ": expected a JSON object");
}

const nlohmann::json* ConfigReader::child(const std::string& key) {
  seen_.insert(key);
  if (!j_.contains(key)) return nullptr;
  return &j_.at(key);
}

void ConfigReader::finish() const {
  for (const auto& item : j_.items()) {
    if (!seen_.count(item.key())) throw ConfigError(context_ + ": unknown key '" + item.key() + "'");
  }
}

nlohmann::json read_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError("cannot open '" + path + "'");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError("'" + path + "': " + e.what());
  }
}

void write_json_file_atomic(const std::string& path, const nlohmann::json& j) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw ConfigError("cannot write '" + tmp + "'");
    out << j.dump() << "\n";
    if (!out.flush()) throw ConfigError("cannot write '" + tmp + "'");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw ConfigError("cannot rename '" + tmp + "' to '" + path + "'");
}

bool inside_directory(const std::string& dir, const std::string& asked, std::string& path, std::string& why) {
  namespace fs = std::filesystem;
  if (dir.empty()) {
    why = "no export directory is set";
    return false;
  }
  const fs::path base = fs::weakly_canonical(fs::absolute(dir));
  const fs::path p = fs::weakly_canonical(fs::absolute(base / asked));  // an absolute `asked` replaces base
  const auto rel = p.lexically_relative(base);
  if (rel.empty() || *rel.begin() == ".." || rel == ".") {
    why = "it is outside the export directory " + base.string();
    return false;
  }
  path = p.string();
  return true;
}

void require(bool ok, const std::string& context, const std::string& field, double value,
             const std::string& why) {
  if (ok) return;
  std::ostringstream s;
  s << context << ": " << field << " = " << value << ": " << why;
  throw ConfigError(s.str());
}

}  // namespace vsearch::core
