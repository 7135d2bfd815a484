#pragma once
// std::to_chars(first, last, double) — the shortest decimal that reads back as the same double,
// fixed or scientific notation, whichever is shorter (fixed on a tie) — byte for byte, at a fraction of
// libstdc++'s cost. The CSV export formats twelve
// doubles a row, and libstdc++'s general-purpose to_chars would dominate the export's CPU.
//
// How: Dragonbox (libdragonbox-dev) finds the digits; they are laid out as libstdc++ does (fixed
// or scientific, whichever is shorter) with wide copies. Magnitudes of 2^53 and more, which
// libstdc++ prints as exact integers in fixed notation, go to std::to_chars itself.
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
