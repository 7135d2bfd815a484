#include "server/pipeline/shard.h"

#include <charconv>

namespace uwbfuse::pipeline {

std::optional<Shard> parse_shard(const std::string& text, std::string* error) {
  const auto fail = [&](const std::string& why) -> std::optional<Shard> {
    if (error) *error = "'" + text + "': " + why;
    return std::nullopt;
  };
  const auto slash = text.find('/');
  if (slash == std::string::npos) return fail("expected K/N, e.g. 0/2 (this instance fuses the tags of shard K of N)");
  std::uint32_t k = 0, n = 0;
  const char* b = text.data();
  const auto rk = std::from_chars(b, b + slash, k);
  const auto rn = std::from_chars(b + slash + 1, b + text.size(), n);
  if (rk.ec != std::errc() || rk.ptr != b + slash || rn.ec != std::errc() || rn.ptr != b + text.size())
    return fail("K and N must be whole numbers, as in 0/2");
  if (n < 1 || n > 1024) return fail("N must be from 1 to 1024");
  if (k >= n) return fail("K must be from 0 to N - 1");
  return Shard{k, n};
}

}  // namespace uwbfuse::pipeline
