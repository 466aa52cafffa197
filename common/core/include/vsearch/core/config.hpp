// Loading config structs from JSON (nlohmann-json): missing keys keep the struct's defaults,
// a key the struct does not know is an error, a wrong type names the key.
//
//   ConfigReader r(json, "map_server");
//   r.get("resolution", cfg.resolution);
//   r.finish();          // throws ConfigError("map_server: unknown key 'resolutoin'")
#pragma once

#include <nlohmann/json.hpp>

#include <set>
#include <stdexcept>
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
    try {
      field = j_.at(key).get<T>();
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

// Throws ConfigError("<context>: <field> = <value>: <why>") unless ok.
void require(bool ok, const std::string& context, const std::string& field, double value,
             const std::string& why);

}  // namespace vsearch::core
