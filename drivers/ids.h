#pragma once
// Device ids as the pipeline spells them: anchor k -> "Ak", tag n -> "Tn".
#include <charconv>
#include <string>

namespace uwbfuse::drivers {

// std::to_chars, not snprintf: the parsers name every range's anchor, and snprintf's format
// machinery would cost more than the rest of a line's parsing.
inline std::string indexed_id(char prefix, int k) {
  char buf[16];
  buf[0] = prefix;
  const auto r = std::to_chars(buf + 1, buf + sizeof buf, k);
  return std::string(buf, r.ptr);  // short: no heap allocation
}

}  // namespace uwbfuse::drivers
