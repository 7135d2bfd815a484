// write_shortest_double must write exactly what std::to_chars(double) writes: the CSV export's
// bytes are defined by append_csv_row's std::to_chars. Compared here over millions of doubles
// chosen to hit every branch: random bit patterns (all magnitudes, the fallback included), the
// fast path's range at random, short decimals (long digit removals), dyadic fractions (exact
// values: ties to even and included bounds), powers of two and ten and their neighbours, and the
// edges (zeros, subnormals, the fast range's ends, the fixed/scientific switch points).
#include <catch2/catch.hpp>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <string_view>

#include "server/store/shortest_double.h"

using uwbfuse::server::store::kShortestDoubleBufferSize;
using uwbfuse::server::store::kShortestDoubleMaxChars;
using uwbfuse::server::store::write_shortest_double;

namespace {

// Counts the doubles whose text differs from std::to_chars and keeps the first few for the report.
struct Comparison {
  long checked = 0;
  long mismatches = 0;
  std::string first;

  void check(double v) {
    if (!std::isfinite(v)) return;
    char mine[kShortestDoubleBufferSize + 8];
    std::memset(mine, '#', sizeof mine);
    char* const end = write_shortest_double(mine, v);
    char ref[kShortestDoubleMaxChars];
    const auto r = std::to_chars(ref, ref + sizeof ref, v);
    ++checked;
    const bool overrun = mine[kShortestDoubleBufferSize] != '#';  // wrote past its scratch bytes
    if (r.ec != std::errc{} || overrun ||
        std::string_view(mine, static_cast<std::size_t>(end - mine)) !=
            std::string_view(ref, static_cast<std::size_t>(r.ptr - ref))) {
      if (++mismatches <= 5) {
        std::uint64_t bits;
        std::memcpy(&bits, &v, sizeof bits);
        first += "bits " + std::to_string(bits) + ": got '" + std::string(mine, end) + "' want '" +
                 std::string(ref, r.ptr) + "'" + (overrun ? " (overran the buffer)" : "") + "\n";
      }
    }
  }
  void check_both_signs(double v) {
    check(v);
    check(-v);
  }
};

double from_bits(std::uint64_t b) {
  double v;
  std::memcpy(&v, &b, sizeof v);
  return v;
}

}  // namespace

TEST_CASE("write_shortest_double writes what std::to_chars writes, over millions of doubles", "[store.csv]") {
  Comparison c;
  std::mt19937_64 rng(20261217);

  SECTION("random bit patterns: every magnitude, fallback included") {
    for (int i = 0; i < 1'000'000; ++i) c.check(from_bits(rng()));
  }
  SECTION("random magnitudes across the fast range and past both ends") {
    std::uniform_real_distribution<double> exponent(-12.0, 17.0);
    for (int i = 0; i < 1'000'000; ++i) {
      const double v = std::pow(10.0, exponent(rng));
      c.check_both_signs(v);
      c.check(std::nextafter(v, 0.0));
    }
  }
  SECTION("short decimals n / 10^k, the digits a sensor or a config writes") {
    for (int i = 0; i < 1'000'000; ++i) {
      const auto n = static_cast<double>(rng() % 100'000'000);
      const int k = static_cast<int>(rng() % 20);
      c.check_both_signs(n / std::pow(10.0, k));
      c.check(n * std::pow(10.0, -k));
    }
  }
  SECTION("dyadic fractions: exactly representable values, where ties and bounds are exact") {
    for (int j = 0; j <= 100; ++j)
      for (std::int64_t odd = 1; odd < 20'000; odd += 2) {
        c.check(std::ldexp(static_cast<double>(odd), -j));
        c.check(std::ldexp(static_cast<double>(rng() | 1), -j - 11));  // 53-bit odd mantissas
      }
  }
  SECTION("powers of two and ten, their neighbours, integers") {
    for (int e = -1074; e <= 1023; ++e) {
      const double v = std::ldexp(1.0, e);
      c.check_both_signs(v);
      c.check(std::nextafter(v, 0.0));
      c.check(std::nextafter(v, std::numeric_limits<double>::infinity()));
    }
    for (int e = -325; e <= 308; ++e) {
      const double v = std::pow(10.0, e);
      c.check_both_signs(v);
      c.check(std::nextafter(v, 0.0));
      c.check(std::nextafter(v, std::numeric_limits<double>::infinity()));
    }
    for (std::int64_t n = 0; n < 200'000; ++n) c.check_both_signs(static_cast<double>(n));
    for (int i = 0; i < 100'000; ++i) c.check(static_cast<double>(rng() >> (rng() % 64)));
  }
  SECTION("edges") {
    for (double v : {0.0, -0.0, 1e21, 1e-7, 1e-5, 1e-4, 1e-3, 1e15, 1e16, 1e17, 123456789012345680.0,
                     4503599627370496.0, 4503599627370495.5, 9007199254740991.0, 9007199254740992.0,
                     0.1, 0.2, 0.3, 1.0 / 3.0, 2.0 / 3.0, 5e-324, 2.2250738585072009e-308,
                     2.2250738585072014e-308, 1.7976931348623157e308, 1.2e-10, 1.1e-10, 9.5367431640625e-07,
                     5.9604644775390625e-08, 0.001, 0.0012, 0.00001, 1000000.0, 100000.0, 1234567.0}) {
      c.check_both_signs(v);
      c.check(std::nextafter(v, 0.0));
      c.check(std::nextafter(v, std::numeric_limits<double>::infinity()));
    }
    for (std::uint64_t b = 1; b < 100'000; ++b) c.check(from_bits(b));  // the smallest subnormals
  }
  INFO(c.first);
  CHECK(c.checked > 0);
  CHECK(c.mismatches == 0);
}

TEST_CASE("write_shortest_double writes the fixed/scientific choice std::to_chars makes", "[store.csv]") {
  // Spelled-out expectations, so a bug shared with the reference (or a reference that changed
  // its mind) shows up as the format the CSV documents, not only as a mismatch.
  const auto text = [](double v) {
    char buf[kShortestDoubleBufferSize];
    return std::string(buf, write_shortest_double(buf, v));
  };
  CHECK(text(0.001) == "0.001");       // tie in length: fixed
  CHECK(text(0.0012) == "0.0012");
  CHECK(text(1e-5) == "1e-05");
  CHECK(text(1e-6) == "1e-06");
  CHECK(text(100.0) == "100");
  CHECK(text(1e6) == "1e+06");
  CHECK(text(123456.0) == "123456");
  CHECK(text(-0.02) == "-0.02");
  CHECK(text(-0.0) == "-0");
  CHECK(text(0.3 + 0.6 * (5 / 97.0)) == "0.3309278350515464");
  CHECK(text(1e21) == "1e+21");
}
