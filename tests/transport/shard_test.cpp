// Shards: the published FNV-1a test vectors, the split it makes, and the K/N option's errors.
#include <catch2/catch.hpp>

#include <string>

#include "server/pipeline/shard.h"

using uwbfuse::pipeline::fnv1a32;
using uwbfuse::pipeline::parse_shard;
using uwbfuse::pipeline::Shard;

TEST_CASE("FNV-1a 32-bit matches the reference values") {
  // Landon Curt Noll's FNV test suite (test_fnv.c, fnv1a_32 vectors).
  CHECK(fnv1a32("") == 0x811c9dc5u);
  CHECK(fnv1a32("a") == 0xe40c292cu);
  CHECK(fnv1a32("foobar") == 0xbf9cf968u);
  CHECK(fnv1a32("chongo was here!\n") == 0xd49930d5u);
}

TEST_CASE("every tag belongs to exactly one of N shards; untagged measurements to all") {
  for (std::uint32_t n : {1u, 2u, 3u, 7u}) {
    int counts[7] = {};
    for (int t = 0; t < 300; ++t) {
      const std::string tag = "T" + std::to_string(t);
      int owners = 0;
      for (std::uint32_t k = 0; k < n; ++k)
        if (Shard{k, n}.owns(tag)) {
          ++owners;
          ++counts[k];
        }
      CHECK(owners == 1);
    }
    // A hash that spreads: no shard gets under half its share of 300 tags.
    for (std::uint32_t k = 0; k < n; ++k) CHECK(counts[k] > 150 / static_cast<int>(n));
    for (std::uint32_t k = 0; k < n; ++k) CHECK(Shard{k, n}.owns(""));
  }
  CHECK(Shard{fnv1a32("T0") % 2, 2}.owns("T0"));
  CHECK_FALSE(Shard{1 - fnv1a32("T0") % 2, 2}.owns("T0"));
}

TEST_CASE("--shard K/N is checked") {
  std::string why;
  const auto s = parse_shard("1/3", &why);
  REQUIRE(s);
  CHECK(s->index == 1);
  CHECK(s->count == 3);
  CHECK_FALSE(parse_shard("3/3", &why));
  CHECK(why.find("K must be from 0 to N - 1") != std::string::npos);
  CHECK_FALSE(parse_shard("0/0", &why));
  CHECK(why.find("N must be from 1 to 1024") != std::string::npos);
  CHECK_FALSE(parse_shard("1", &why));
  CHECK(why.find("expected K/N") != std::string::npos);
  CHECK_FALSE(parse_shard("a/2", &why));
  CHECK(why.find("whole numbers") != std::string::npos);
  CHECK_FALSE(parse_shard("0/2x", &why));
  CHECK_FALSE(parse_shard("-1/2", &why));
}
