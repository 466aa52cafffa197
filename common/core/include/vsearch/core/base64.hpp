// Base64 (RFC 4648, with padding), by OpenSSL: the bytes of files carried in a recording's JSON
// metadata, and of images and grids in the live view's JSON messages.
#pragma once

#include <cstddef>
#include <string>

namespace vsearch::core {

std::string base64_encode(const void* data, std::size_t size);
inline std::string base64_encode(const std::string& bytes) { return base64_encode(bytes.data(), bytes.size()); }
// Throws std::invalid_argument when text is not base64.
std::string base64_decode(const std::string& text);

}  // namespace vsearch::core
