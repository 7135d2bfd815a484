#pragma once
// What the line-oriented parsers (TREK1000, DWM1001, raw TWR) share: assembling lines from
// arbitrary chunks in a fixed buffer, and the small text checks they make on a line.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>

#include "drivers/measurement.h"

namespace uwbfuse::drivers {

// Collects bytes into lines of at most N characters. CR and LF both end a line; empty lines are
// skipped. A longer line is dropped whole (never split into two half-lines) and counted, both in
// overlong() and in the parser's bad_frames.
template <std::size_t N>
class LineAssembler {
 public:
  // Counts the bytes in `counters`, calls on_line(std::string_view) for each complete line.
  // A line that lies whole inside the chunk is handed over in place (no copy); only a line cut
  // by a chunk boundary is assembled in the buffer.
  template <class OnLine>
  void feed(const std::uint8_t* data, std::size_t size, ParserCounters& counters, OnLine&& on_line) {
    counters.bytes += size;
    const char* p = reinterpret_cast<const char*>(data);
    const char* const end = p + size;
    while (p < end) {
      const char* eol = p;
      while (eol < end && *eol != '\n' && *eol != '\r') ++eol;
      const std::size_t n = static_cast<std::size_t>(eol - p);
      if (eol == end) {  // the line goes on in the next chunk
        append(p, n);
        return;
      }
      if (len_ == 0 && !overflow_) {
        if (n > N) {
          ++counters.bad_frames;
          ++overlong_;
        } else if (n > 0) {
          on_line(std::string_view(p, n));
        }
      } else {
        append(p, n);
        if (overflow_) {
          ++counters.bad_frames;
          ++overlong_;
        } else if (len_ > 0) {
          on_line(std::string_view(buf_.data(), len_));
        }
        len_ = 0;
        overflow_ = false;
      }
      p = eol + 1;
    }
  }

  std::uint64_t overlong() const { return overlong_; }

 private:
  void append(const char* p, std::size_t n) {
    if (overflow_) return;
    if (n > N - len_) {
      overflow_ = true;  // keep dropping until the end of this line
      return;
    }
    std::memcpy(buf_.data() + len_, p, n);
    len_ += n;
  }

  std::array<char, N> buf_{};
  std::uint64_t overlong_ = 0;
  std::size_t len_ = 0;
  bool overflow_ = false;
};

// Printable ASCII (and tabs) only: such a line is text a device printed (banner, prompt, reply),
// not corrupted bytes.
inline bool is_printable_text(std::string_view s) {
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if ((u < 0x20 && u != '\t') || u > 0x7e) return false;
  }
  return true;
}

// A non-negative decimal of at most three digits, no larger than max_value (ids, counts, quality).
inline bool parse_small_decimal(std::string_view s, int max_value, int& out) {
  if (s.empty() || s.size() > 3) return false;
  int v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + (c - '0');
  }
  if (v > max_value) return false;
  out = v;
  return true;
}

inline std::string_view trim_blanks(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

}  // namespace uwbfuse::drivers
