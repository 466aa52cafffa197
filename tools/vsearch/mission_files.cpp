// A mission's files carried in its recording (see mission_files.hpp).
#include "mission_files.hpp"

#include "vsearch/core/base64.hpp"

#include <openssl/evp.h>

#include <fstream>
#include <iomanip>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace vsearch::launcher {

namespace fs = std::filesystem;

namespace {

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error(p.string() + ": cannot open");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The values worth checking: what a service reads from a path (contains '/' and has an extension).
bool looks_like_file(const std::string& a) {
  return a.find('/') != std::string::npos && fs::path(a).has_extension() && a.find(',') == std::string::npos;
}

}  // namespace

std::string sha256_hex(const std::string& bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(), &EVP_MD_CTX_free);
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1 ||
      EVP_DigestUpdate(ctx.get(), bytes.data(), bytes.size()) != 1 || EVP_DigestFinal_ex(ctx.get(), md, &len) != 1)
    throw std::runtime_error("sha256: OpenSSL failed");
  std::ostringstream s;
  for (unsigned i = 0; i < len; ++i) s << std::hex << std::setw(2) << std::setfill('0') << static_cast<int>(md[i]);
  return s.str();
}

nlohmann::json embed_files(const nlohmann::json& services, std::size_t max_bytes) {
  nlohmann::json files = nlohmann::json::object();
  for (const auto& s : services)
    for (const auto& a : s.value("args", nlohmann::json::array())) {
      if (!a.is_string()) continue;
      const std::string path = a.get<std::string>();
      std::error_code ec;
      if (files.contains(path) || !fs::is_regular_file(path, ec)) continue;
      const std::string bytes = read_all(path);
      nlohmann::json f = {{"sha256", sha256_hex(bytes)}, {"bytes", bytes.size()}};
      if (bytes.size() <= max_bytes) f["base64"] = core::base64_encode(bytes);
      files[path] = f;
    }
  return files;
}

nlohmann::json resolve_files(const nlohmann::json& services, const nlohmann::json& files, const fs::path& dir,
                             const std::vector<std::string>& overrides, std::vector<std::string>* notes) {
  std::map<std::string, std::string> given;
  for (const auto& o : overrides) {
    const auto eq = o.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == o.size())
      throw std::runtime_error("--file needs RECORDED=LOCAL, not '" + o + "'");
    given[o.substr(0, eq)] = o.substr(eq + 1);
  }
  std::map<std::string, std::string> resolved;  // recorded path -> local path
  std::vector<std::string> missing;
  auto note = [&](const std::string& n) {
    if (notes) notes->push_back(n);
  };
  auto resolve = [&](const std::string& path) -> std::string {
    if (auto it = resolved.find(path); it != resolved.end()) return it->second;
    std::string local = path;
    std::error_code ec;
    if (auto g = given.find(path); g != given.end()) {
      local = g->second;
      if (!fs::is_regular_file(local, ec)) missing.push_back(path + " (given as " + local + ": no such file)");
      note(path + ": " + local + " (--file)");
    } else if (files.contains(path)) {
      const auto& f = files[path];
      const std::string want = f.value("sha256", "");
      const bool here = fs::is_regular_file(path, ec);
      if (here && sha256_hex(read_all(path)) == want) {
        // the same bytes where the mission had them
      } else if (f.contains("base64")) {
        const fs::path copy = dir / (want.substr(0, 12) + "-" + fs::path(path).filename().string());
        fs::create_directories(dir);
        std::ofstream(copy, std::ios::binary) << core::base64_decode(f["base64"].get<std::string>());
        if (sha256_hex(read_all(copy)) != want) throw std::runtime_error(path + ": the embedded copy is corrupt");
        local = copy.string();
        note(path + ": the recording's copy (" + (here ? "the local file differs" : "not on this machine") + ") -> " +
             local);
      } else {
        missing.push_back(path + " (sha256 " + want + ", " + std::to_string(f.value("bytes", 0ul)) + " bytes, " +
                          (here ? "the local file differs" : "not on this machine") +
                          ", too large to be in the recording)");
      }
    } else if (looks_like_file(path) && !fs::exists(path, ec)) {
      missing.push_back(path + " (not on this machine; the recording carries no copy: made by an older build)");
    }
    resolved[path] = local;
    return local;
  };
  nlohmann::json out = services;
  for (auto& s : out)
    for (auto& a : s["args"])
      if (a.is_string()) a = resolve(a.get<std::string>());
  if (!missing.empty()) {
    std::string what = "the recording's services need files that are not here (give each with --file RECORDED=LOCAL):";
    for (const auto& m : missing) what += "\n  " + m;
    throw std::runtime_error(what);
  }
  return out;
}

}  // namespace vsearch::launcher
