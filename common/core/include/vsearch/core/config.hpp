// Loading config structs from JSON (nlohmann-json): missing keys keep the struct's defaults,
// a key the struct does not know is an error, a wrong type or an integer out of the field's range
// names the key.
//
//   ConfigReader r(json, "map_server");
//   r.get("resolution", cfg.resolution);
//   r.finish();          // throws ConfigError("map_server: unknown key 'resolutoin'")
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <limits>
#include <set>
#include <stdexcept>
#include <type_traits>
#include <string>

namespace vsearch::core {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ConfigReader {
 public:
  ConfigReader(const nlohmann::json& j, std::string context);

  template <typename T>
  void get(const std::string& key, T& field) {
    seen_.insert(key);
    if (!j_.contains(key)) return;
    const nlohmann::json& v = j_.at(key);
    // nlohmann converts -1 to 18446744073709551615 for an unsigned field and 2.5 to 2 for an
    // int one, silently: an integer field takes only an integer JSON number in its range.
    if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
      if (!v.is_number_integer())
        throw ConfigError(context_ + ": key '" + key + "': " + v.dump() + " is not an integer");
      bool fits;
      if (v.is_number_unsigned()) {
        fits = v.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<T>::max());
      } else {
        const std::int64_t x = v.get<std::int64_t>();
        if constexpr (std::is_signed_v<T>)
          fits = x >= static_cast<std::int64_t>(std::numeric_limits<T>::min()) &&
                 x <= static_cast<std::int64_t>(std::numeric_limits<T>::max());
        else
          fits = x >= 0 && static_cast<std::uint64_t>(x) <= static_cast<std::uint64_t>(std::numeric_limits<T>::max());
      }
      if (!fits) throw ConfigError(context_ + ": key '" + key + "': " + v.dump() + " is out of range for this field");
    }
    try {
      field = v.get<T>();
    } catch (const nlohmann::json::exception& e) {
      throw ConfigError(context_ + ": key '" + key + "': " + e.what());
    }
  }

  // A nested object, read by the caller with a reader of its own.
  const nlohmann::json* child(const std::string& key);

  void finish() const;

 private:
  nlohmann::json j_;
  std::string context_;
  std::set<std::string> seen_;
};

// Reads a JSON file; throws ConfigError naming the file and the parse error.
nlohmann::json read_json_file(const std::string& path);

// Writes j to path atomically (path.tmp, then rename): a kill at any moment leaves the old file
// or the new one, never a part. The services' persisted state (--state-dir) is written so.
void write_json_file_atomic(const std::string& path, const nlohmann::json& j);

// Where a request may write: asked (relative to dir, or absolute) resolved, symbolic links and
// ".." included, must lie strictly inside dir. True with path set; false with why set ("it is
// outside the export directory ..."; an empty dir: "no export directory").
bool inside_directory(const std::string& dir, const std::string& asked, std::string& path, std::string& why);

// Throws ConfigError("<context>: <field> = <value>: <why>") unless ok.
void require(bool ok, const std::string& context, const std::string& field, double value,
             const std::string& why);

}  // namespace vsearch::core
