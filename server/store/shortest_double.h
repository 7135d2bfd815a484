#pragma once
// std::to_chars(first, last, double) — the shortest decimal that reads back as the same double,
// fixed or scientific notation, whichever is shorter (fixed on a tie) — byte for byte, at about a
// quarter of libstdc++'s cost for the magnitudes a fix holds. The CSV export formats twelve
// doubles a row, and libstdc++'s to_chars was half of the export's CPU (callgrind, Dec 2026).
//
// How: Ryu's digit search (the one libstdc++'s to_chars runs), but the scaled value and interval
// bounds are computed exactly with one 64x64->128-bit multiply by 5^k instead of Ryu's 128-bit
// power tables, which covers 1.2e-10 <= |v| < 2^52; zero is written directly, and everything
// else (subnormals, tiny and huge magnitudes) is passed to std::to_chars itself.
// tests/server/store_shortest_double_test.cpp compares the two over millions of doubles.

namespace uwbfuse::server::store {

// The longest result: "-2.2250738585072014e-308" is 24 characters.
inline constexpr int kShortestDoubleMaxChars = 24;
// What the caller must make writable at `p`: more than the result, because the digits are moved
// with fixed-size copies and bytes past the returned end are scratch.
inline constexpr int kShortestDoubleBufferSize = 40;

// Writes `v` (finite) at `p` as std::to_chars(p, p + kShortestDoubleMaxChars, v) does and returns
// the end of it; bytes from there up to p + kShortestDoubleBufferSize may be overwritten.
char* write_shortest_double(char* p, double v);

}  // namespace uwbfuse::server::store
