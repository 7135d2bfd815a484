#include "server/store/shortest_double.h"

#include <charconv>
#include <cstdint>
#include <cstring>
#include <dragonbox/dragonbox.h>

namespace uwbfuse::server::store {
namespace {

constexpr std::uint64_t kPow10[20] = {1ULL, 10ULL, 100ULL, 1000ULL, 10000ULL, 100000ULL, 1000000ULL,
    10000000ULL, 100000000ULL, 1000000000ULL, 10000000000ULL, 100000000000ULL, 1000000000000ULL,
    10000000000000ULL, 100000000000000ULL, 1000000000000000ULL, 10000000000000000ULL,
    100000000000000000ULL, 1000000000000000000ULL, 10000000000000000000ULL};

int decimal_length(std::uint64_t x) {  // x > 0
  const int t = ((64 - __builtin_clzll(x)) * 1233) >> 12;  // floor(log10(2^bits)) estimate
  return t + (x >= kPow10[t] ? 1 : 0);
}

constexpr char kDigitPairs[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

void write_pair(char* d, std::uint32_t two_digits) { std::memcpy(d, kDigitPairs + 2 * two_digits, 2); }

// Writes v < 10^8 as exactly eight digits (leading zeros): independent 32-bit steps, no loop.
void write_8_digits(char* d, std::uint32_t v) {
  const std::uint32_t hi = v / 10'000, lo = v % 10'000;
  write_pair(d, hi / 100);
  write_pair(d + 2, hi % 100);
  write_pair(d + 4, lo / 100);
  write_pair(d + 6, lo % 100);
}

// Writes the n decimal digits of x to d[0..n): eight at a time from the right, then pairs.
void write_digits(char* d, std::uint64_t x, int n) {
  while (n > 8) {
    const std::uint64_t q = x / 100'000'000;
    n -= 8;
    write_8_digits(d + n, static_cast<std::uint32_t>(x - q * 100'000'000));
    x = q;
  }
  auto y = static_cast<std::uint32_t>(x);  // < 10^8
  char* p = d + n;
  while (y >= 100) {
    const std::uint32_t q = y / 100;
    p -= 2;
    write_pair(p, y - q * 100);
    y = q;
  }
  if (y >= 10) {
    write_pair(p - 2, y);
  } else {
    p[-1] = static_cast<char>('0' + y);
  }
}

}  // namespace

char* write_shortest_double(char* p, double v) {
  std::uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  const bool negative = (bits >> 63) != 0;
  if ((bits << 1) == 0) {  // to_chars writes "0" and "-0"
    if (negative) *p++ = '-';
    *p++ = '0';
    return p;
  }
  // libstdc++ prints an integer of 2^53 or more in full (its exact value), not as the shortest
  // digits padded with zeros: leave those to it (a fix never holds one).
  if ((bits & ~(std::uint64_t{1} << 63)) >= 0x4340000000000000ULL) return std::to_chars(p, p + kShortestDoubleMaxChars, v).ptr;
  // Dragonbox (Jeon, 2020; Debian's libdragonbox-dev): the shortest decimal in v's rounding
  // interval, the closest one to v among those, ties to even: the digits Ryu, and so libstdc++'s
  // to_chars, choose. Trailing zeros removed; the sign is handled here.
  const auto d = jkj::dragonbox::to_decimal(v, jkj::dragonbox::policy::sign::ignore);

  // The digits are moved into place with fixed-size copies (a few wide loads and stores rather
  // than a loop per character); what lands past the returned end is scratch, hence the buffer size.
  char digits[32];
  const int n = decimal_length(d.significand);  // <= 17: a shortest form
  write_digits(digits, d.significand, n);
  const int e = d.exponent + n - 1;  // the scientific exponent: d1.d2d3... x 10^e
  const int abs_e = e < 0 ? -e : e;
  // As std::to_chars chooses: the shorter of %f and %e style, %f on a tie.
  const int sci_len = n + (n > 1 ? 1 : 0) + 2 + (abs_e >= 100 ? 3 : 2);
  const int fixed_len = e >= 0 ? (n <= e + 1 ? e + 1 : n + 1) : n + 1 - e;
  if (negative) *p++ = '-';
  if (fixed_len <= sci_len) {
    // In range e is -4..15 here: at most 3 zeros after "0.", at most 5 after the digits.
    if (e < 0) {  // 0.000ddd
      std::memcpy(p, "0.000000", 8);
      std::memcpy(p + 1 - e, digits, 18);
      return p + fixed_len;
    }
    if (n <= e + 1) {  // ddd000
      std::memcpy(p, digits, 18);
      std::memcpy(p + n, "00000000", 8);
      return p + fixed_len;
    }
    std::memcpy(p, digits, 16);  // ddd.ddd, e + 1 <= 16 integer digits
    p[e + 1] = '.';
    std::memcpy(p + e + 2, digits + e + 1, 16);
    return p + fixed_len;
  }
  p[0] = digits[0];
  if (n > 1) {
    p[1] = '.';
    std::memcpy(p + 2, digits + 1, 17);
  }
  p += n + (n > 1 ? 1 : 0);
  *p++ = 'e';
  *p++ = e < 0 ? '-' : '+';
  if (abs_e >= 100) *p++ = static_cast<char>('0' + abs_e / 100);
  *p++ = static_cast<char>('0' + abs_e / 10 % 10);
  *p++ = static_cast<char>('0' + abs_e % 10);
  return p;
}

}  // namespace uwbfuse::server::store
