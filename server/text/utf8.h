#pragma once
// Length limits are in characters, as their messages say: a name of 64 characters in Korean or
// with accents is 64, not its 100-odd UTF-8 bytes. Strings reach the limits from nlohmann::json
// (which refuses invalid UTF-8) or from the command line.
#include <cstddef>
#include <string_view>

namespace uwbfuse::server::text {

// The number of Unicode code points of valid UTF-8 (every byte that does not continue a sequence).
inline std::size_t utf8_characters(std::string_view s) {
  std::size_t n = 0;
  for (const unsigned char c : s) n += (c & 0xC0) != 0x80;
  return n;
}

}  // namespace uwbfuse::server::text
