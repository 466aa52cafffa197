// The files a mission's services read (robot description, configs, scene, object model, ...),
// carried in its recording so that `vsearch replay --recompute` runs anywhere: in containers the
// services name files by their container paths (/opt/vsearch/...), on another host or after a
// rebuild the launcher's out/state may be gone. The launcher's "vsearch.mission" metadata keeps
// {"files": {PATH: {"sha256", "bytes", "base64"?}}}; replay uses a local file with the same digest
// at the same path, or writes the embedded copy, or says exactly which file is missing.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace vsearch::launcher {

// Files up to this size travel in the recording; larger ones only by digest.
inline constexpr std::size_t kEmbedMaxBytes = 32u << 20;

// sha256 of the bytes, lower-case hex.
std::string sha256_hex(const std::string& bytes);

// Every argument of the launch list (services_json's "args") that names a regular file, with its
// digest, size and (up to max_bytes) contents. Keys are the paths as the arguments give them.
nlohmann::json embed_files(const nlohmann::json& services, std::size_t max_bytes = kEmbedMaxBytes);

// The launch list with each recorded file resolved for this machine: the same path when it holds
// the same bytes, else the embedded copy written under dir. `overrides` (OLD=NEW from the command
// line) replace a path outright. Throws naming every file that can be found neither way.
nlohmann::json resolve_files(const nlohmann::json& services, const nlohmann::json& files, const std::filesystem::path& dir,
                             const std::vector<std::string>& overrides, std::vector<std::string>* notes = nullptr);

}  // namespace vsearch::launcher
