#include "server/store/shortest_double.h"

#include <array>
#include <charconv>
#include <cstdint>
#include <cstring>

namespace uwbfuse::server::store {
namespace {

__extension__ typedef unsigned __int128 u128;  // GCC and Clang on 64-bit targets

// 5^k fits 64 bits up to k = 27, so mantissa (55 bits) x 5^k fits the 128-bit product.
constexpr std::uint32_t kMaxPow5 = 27;
constexpr auto kPow5 = [] {
  std::array<std::uint64_t, kMaxPow5 + 1> t{};
  t[0] = 1;
  for (std::uint32_t i = 1; i <= kMaxPow5; ++i) t[i] = t[i - 1] * 5;
  return t;
}();

// floor(e * log10(5)), exact for 0 <= e <= 2620 (Ryu's log10Pow5).
constexpr std::uint32_t log10_pow5(std::uint32_t e) { return (e * 732923) >> 20; }

struct Decimal {
  std::uint64_t digits;  // no trailing zeros unless the interval forced them
  int exponent;          // value = digits * 10^exponent
};

// Removes D decimal digits from the three scaled values at once if the interval (vm, vp] still
// holds a multiple of D: Ryu removes one digit per loop turn; the condition is monotone in the
// number of digits, so 16, 8, 4, 2, 1 at a time lands on the same count with constant divisors.
template <std::uint64_t D>
inline void remove_digits(std::uint64_t& vr, std::uint64_t& vp, std::uint64_t& vm, int& removed, int count,
                          bool& round_up) {
  if (vp / D <= vm / D) return;
  const std::uint64_t q = vr / D;
  round_up = vr - q * D >= D / 2;  // the most significant digit removed is >= 5
  vr = q;
  vp /= D;
  vm /= D;
  removed += count;
}

// floor(x / 2^s) for a quotient known to fit 64 bits, 1 <= s <= 63: two 64-bit shifts.
inline std::uint64_t shift_right(u128 x, std::uint32_t s) {
  return static_cast<std::uint64_t>(x >> 64) << (64 - s) | static_cast<std::uint64_t>(x) >> s;
}
inline bool low_bits_zero(u128 x, std::uint32_t s) {
  return (static_cast<std::uint64_t>(x) & ((std::uint64_t{1} << s) - 1)) == 0;
}

// Ryu's shortest-decimal search (d2d, the branch for binary exponents below zero) on exact
// values: vr, vp, vm are floor(v, upper bound, lower bound x 10^k), their "exact" flags are the
// remainders, which is what Ryu's trailing-zero bookkeeping tracks. Returns false outside the
// range the 64-bit power table covers.
bool to_decimal(std::uint64_t ieee_mantissa, std::uint32_t ieee_exponent, Decimal& out) {
  // v = m2 * 2^e2 with two extra bits for the interval's half-steps, as in Ryu.
  if (ieee_exponent == 0 || ieee_exponent > 1074) return false;  // subnormal, or |v| >= 2^52
  const std::uint32_t i = 1077 - ieee_exponent;                  // -e2 >= 3
  const std::uint32_t q = log10_pow5(i) - 1;
  const std::uint32_t k = i - q;                                 // the values are scaled by 10^k
  if (k > kMaxPow5 || q > 63) return false;                      // |v| below about 1.2e-10
  const std::uint64_t m2 = ieee_mantissa | (std::uint64_t{1} << 52);
  const bool accept_bounds = (m2 & 1) == 0;
  const std::uint64_t mv = 4 * m2;
  // Bounds: mv + 2 and mv - 2 in these units, mv - 1 below a power of two (a closer neighbour).
  const std::uint64_t below = ieee_mantissa != 0 || ieee_exponent <= 1 ? 2 : 1;
  const std::uint64_t pow5 = kPow5[k];
  const u128 r = static_cast<u128>(mv) * pow5;      // one multiply: the bounds are r -/+ multiples
  const u128 up = r + static_cast<u128>(2 * pow5);  // of 5^k (< 2^63, so 2 x 5^k fits)
  const u128 lo = r - static_cast<u128>(below * pow5);
  std::uint64_t vr = shift_right(r, q);
  std::uint64_t vp = shift_right(up, q);
  std::uint64_t vm = shift_right(lo, q);
  bool vr_exact = low_bits_zero(r, q);
  bool vm_exact = accept_bounds && low_bits_zero(lo, q);
  if (!accept_bounds && low_bits_zero(up, q)) --vp;  // an excluded upper bound
  int removed = 0;
  std::uint64_t output;
  if (vm_exact || vr_exact) {
    // Ryu's general case: ties to even and an included lower bound need digit by digit.
    std::uint32_t last = 0;
    while (vp / 10 > vm / 10) {
      vm_exact &= vm % 10 == 0;
      vr_exact &= last == 0;
      last = static_cast<std::uint32_t>(vr % 10);
      vr /= 10, vp /= 10, vm /= 10, ++removed;
    }
    if (vm_exact) {
      while (vm % 10 == 0) {
        vr_exact &= last == 0;
        last = static_cast<std::uint32_t>(vr % 10);
        vr /= 10, vp /= 10, vm /= 10, ++removed;
      }
    }
    if (vr_exact && last == 5 && vr % 2 == 0) last = 4;  // exactly ...50..0: round to even
    output = vr + ((vr == vm && (!accept_bounds || !vm_exact)) || last >= 5);
  } else {
    bool round_up = false;
    remove_digits<10'000'000'000'000'000>(vr, vp, vm, removed, 16, round_up);
    remove_digits<100'000'000>(vr, vp, vm, removed, 8, round_up);
    remove_digits<10'000>(vr, vp, vm, removed, 4, round_up);
    remove_digits<100>(vr, vp, vm, removed, 2, round_up);
    remove_digits<10>(vr, vp, vm, removed, 1, round_up);
    output = vr + (vr == vm || round_up);
  }
  out = {output, removed - static_cast<int>(k)};
  return true;
}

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
  const std::uint64_t ieee_mantissa = bits & ((std::uint64_t{1} << 52) - 1);
  const auto ieee_exponent = static_cast<std::uint32_t>((bits >> 52) & 0x7ff);
  const bool negative = (bits >> 63) != 0;
  if (ieee_exponent == 0 && ieee_mantissa == 0) {  // to_chars writes "0" and "-0"
    if (negative) *p++ = '-';
    *p++ = '0';
    return p;
  }
  Decimal d;
  if (!to_decimal(ieee_mantissa, ieee_exponent, d)) return std::to_chars(p, p + kShortestDoubleMaxChars, v).ptr;

  // The digits are moved into place with fixed-size copies (a few wide loads and stores rather
  // than a loop per character); what lands past the returned end is scratch, hence the buffer size.
  char digits[32];
  const int n = decimal_length(d.digits);  // <= 17: a shortest form
  write_digits(digits, d.digits, n);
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
