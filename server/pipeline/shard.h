#pragma once
// Which tags one of N instances fuses (`serve --shard K/N`, docs/scale-out.md): a tag belongs to
// shard FNV-1a-32(the tag id's bytes) mod N. A stable hash, so every instance (and every program
// that routes tags to instances) agrees without talking to the others.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace uwbfuse::pipeline {

// FNV-1a, 32 bits (offset basis 2166136261, prime 16777619).
constexpr std::uint32_t fnv1a32(std::string_view s) {
  std::uint32_t h = 2166136261u;
  for (const char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 16777619u;
  }
  return h;
}

struct Shard {
  std::uint32_t index = 0;
  std::uint32_t count = 1;  // 1: every tag
  // Measurements without a tag (anchor positions, anchor-to-anchor ranges) belong to every shard.
  bool owns(std::string_view tag) const { return count <= 1 || tag.empty() || fnv1a32(tag) % count == index; }
};

// "K/N", 0 <= K < N <= 1024; nullopt with *error saying what is wrong.
std::optional<Shard> parse_shard(const std::string& text, std::string* error);

}  // namespace uwbfuse::pipeline
