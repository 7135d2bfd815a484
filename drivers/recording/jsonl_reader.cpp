#include "drivers/recording/jsonl_reader.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <system_error>
#include <utility>

#include <fast_float/fast_float.h>

namespace uwbfuse::drivers {
namespace {

enum Key : int { kType, kT, kTag, kAnchor, kId, kD, kRssi, kFpRssi, kX, kY, kZ, kAx, kAy, kAz, kGx, kGy, kGz,
                 kRaw, kFrom, kTo, kNumKeys, kOther = kNumKeys };

constexpr std::string_view kKeyNames[kNumKeys] = {"type", "t", "tag", "anchor", "id", "d", "rssi", "fp_rssi", "x", "y",
                                                  "z", "ax", "ay", "az", "gx", "gy", "gz", "raw", "from", "to"};
enum class Kind { Number, String, Bool };
constexpr Kind kKeyKinds[kNumKeys] = {Kind::String, Kind::Number, Kind::String, Kind::String, Kind::String,
                                      Kind::Number, Kind::Number, Kind::Number, Kind::Number, Kind::Number,
                                      Kind::Number, Kind::Number, Kind::Number, Kind::Number, Kind::Number,
                                      Kind::Number, Kind::Number, Kind::Bool,   Kind::String, Kind::String};
static_assert(kNumKeys <= 32, "LineFields::have is a 32-bit mask");
constexpr const char* kKindName[] = {"a number", "a string", "true or false"};

constexpr std::size_t kMaxIdLength = 64;   // bytes of the decoded (UTF-8) string
constexpr std::size_t kMaxKeyLength = 8;   // longer keys cannot be known ones
// Unknown fields may nest; deeper than this is refused (a clear error, not a deep recursion).
constexpr int kMaxDepth = 256;

// A key of at most 7 bytes ("fp_rssi") as one integer: its bytes, and its length in the top byte
// (so "t" and "t\u0000" differ). Every known key fits; comparing integers, not strings, because
// this runs for every key of every line.
constexpr std::size_t kMaxPackedKey = 7;
static_assert(kMaxPackedKey < 8, "the length byte must stay clear of the key's bytes");
constexpr std::uint64_t pack_key(std::string_view k) {
  std::uint64_t code = static_cast<std::uint64_t>(k.size()) << 56;
  for (std::size_t i = 0; i < k.size(); ++i) code |= static_cast<std::uint64_t>(static_cast<unsigned char>(k[i])) << (8 * i);
  return code;
}
constexpr auto kKeyCodes = [] {
  std::array<std::uint64_t, kNumKeys> codes{};
  for (int i = 0; i < kNumKeys; ++i) codes[i] = pack_key(kKeyNames[i]);
  return codes;
}();
static_assert([] {
  for (const auto k : kKeyNames)
    if (k.size() > kMaxPackedKey) return false;
  return true;
}());

// A perfect hash of the known keys' codes into 64 slots, (code * M) >> 58, with the first odd M
// from a fixed start that separates them all (found at compile time).
constexpr int kKeySlotBits = 6;
constexpr int key_slot(std::uint64_t code, std::uint64_t mul) { return static_cast<int>((code * mul) >> (64 - kKeySlotBits)); }
constexpr std::uint64_t kKeyHashMul = [] {
  for (std::uint64_t mul = 0x9E3779B97F4A7C15u;; mul += 2) {
    std::uint64_t used = 0;
    bool clash = false;
    for (const auto code : kKeyCodes) {
      const std::uint64_t bit = std::uint64_t{1} << key_slot(code, mul);
      clash = clash || (used & bit);
      used |= bit;
    }
    if (!clash) return mul;
  }
}();
constexpr auto kKeySlots = [] {
  std::array<std::int8_t, 1 << kKeySlotBits> slots{};
  for (auto& s : slots) s = -1;
  for (int i = 0; i < kNumKeys; ++i) slots[key_slot(kKeyCodes[i], kKeyHashMul)] = static_cast<std::int8_t>(i);
  return slots;
}();

int key_of_code(std::uint64_t code) {
  const int i = kKeySlots[key_slot(code, kKeyHashMul)];
  return i >= 0 && kKeyCodes[i] == code ? i : kOther;
}

int key_index(std::string_view k) { return k.size() > kMaxPackedKey ? kOther : key_of_code(pack_key(k)); }

// Byte classes as one table look-up each: these run for every byte of every line.
enum : std::uint8_t { kWs = 1, kPlain = 2 };
constexpr auto kByteClass = [] {
  std::array<std::uint8_t, 256> c{};
  for (int u = 0x20; u < 0x80; ++u) c[u] = u == '"' || u == '\\' ? 0 : kPlain;   // stands for itself in a string
  for (const int u : {' ', '\t', '\r', '\n'}) c[u] |= kWs;
  return c;
}();
bool is_ws(char c) { return kByteClass[static_cast<unsigned char>(c)] & kWs; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }
// Printable ASCII that stands for itself inside a JSON string.
bool is_plain(char c) { return kByteClass[static_cast<unsigned char>(c)] & kPlain; }

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// The known top-level fields of one line, in fixed-size buffers (no allocation per line).
struct LineFields {
  std::uint32_t have = 0;
  double num[kNumKeys] = {};
  char str[kNumKeys][kMaxIdLength] = {};
  std::uint8_t len[kNumKeys] = {};
  bool flag = false;
  std::string error;   // only written when the line is malformed

  bool has(int k) const { return (have >> k) & 1u; }
  std::string_view sv(int k) const { return {str[k], len[k]}; }
};

// A strict JSON parser for one line holding one object (RFC 8259: grammar, escapes including
// \u with surrogate pairs, UTF-8 validity). Known top-level fields are decoded into Fields;
// everything else is validated and skipped. Numbers are read with fast_float, which is
// correctly rounded, so the writer's shortest round-trip output reads back bit for bit.
class LineParser {
 public:
  LineParser(std::string_view line, LineFields& f)
      : begin_(line.data()), p_(line.data()), end_(line.data() + line.size()), f_(f) {}

  bool parse() {
    if (end_ - p_ >= 3 && std::memcmp(p_, "\xEF\xBB\xBF", 3) == 0) p_ += 3;   // UTF-8 byte order mark
    ws();
    if (p_ == end_) return syntax("empty line");
    if (*p_ != '{') {
      if (*p_ == '[' || *p_ == '"' || *p_ == '-' || is_digit(*p_) || *p_ == 't' || *p_ == 'f' || *p_ == 'n')
        return fail("line is not a JSON object");
      return syntax("expected '{'");
    }
    ++p_;
    ws();
    if (p_ < end_ && *p_ == '}') {
      ++p_;
    } else {
      for (;;) {
        if (!member()) return false;
        ws();
        if (p_ == end_) return syntax("unterminated object");
        if (*p_ == ',') {
          ++p_;
          ws();
          continue;
        }
        if (*p_ == '}') {
          ++p_;
          break;
        }
        return syntax("expected ',' or '}'");
      }
    }
    ws();
    if (p_ != end_) return fail("invalid JSON at column " + std::to_string(column()) + ": text after the object");
    return true;
  }

 private:
  std::size_t column() const { return static_cast<std::size_t>(p_ - begin_) + 1; }
  bool fail(std::string message) {
    if (f_.error.empty()) f_.error = std::move(message);
    return false;
  }
  bool syntax(const char* what) { return fail("invalid JSON at column " + std::to_string(column()) + ": " + what); }
  bool syntax_at(const char* at, const char* what) {
    p_ = at;
    return syntax(what);
  }
  bool field_error(int k, const char* what) {
    std::string message("field \"");
    message.append(kKeyNames[k]).append("\" ").append(what);
    return fail(std::move(message));
  }
  void ws() {
    while (p_ < end_ && is_ws(*p_)) ++p_;
  }

  bool member() {
    if (p_ == end_ || *p_ != '"') return syntax("expected a string key");
    int k = kOther;
    if (!packed_key(k)) {
      char key[kMaxKeyLength];
      std::size_t key_len = 0;
      bool key_long = false;
      if (!read_string(key, sizeof key, key_len, key_long)) return false;
      if (!key_long) k = key_index({key, key_len});
    }
    ws();
    if (p_ == end_ || *p_ != ':') return syntax("expected ':'");
    ++p_;
    ws();
    if (k == kOther) return skip_value();
    return known_value(k);
  }

  // p_ at the opening quote of a key. The usual key, at most kMaxPackedKey bytes of plain ASCII,
  // is packed as it is scanned and looked up (no copy, no second pass over it); false leaves
  // p_ alone for read_string (escapes, other bytes, longer keys, errors).
  bool packed_key(int& k) {
    const char* q = p_ + 1;
    std::uint64_t code = 0;
    std::size_t n = 0;
    for (; q < end_ && n <= kMaxPackedKey && is_plain(*q); ++q, ++n)
      code |= static_cast<std::uint64_t>(static_cast<unsigned char>(*q)) << (8 * n);
    if (q == end_ || *q != '"' || n > kMaxPackedKey) return false;
    k = key_of_code(code | static_cast<std::uint64_t>(n) << 56);
    p_ = q + 1;
    return true;
  }

  bool known_value(int k) {
    if (p_ == end_) return syntax("expected a value");
    const char c = *p_;
    const Kind want = kKeyKinds[k];
    const auto wrong = [&] { return field_error(k, (std::string("must be ") + kKindName[static_cast<int>(want)]).c_str()); };
    if (c == '"') {
      if (want != Kind::String) return wrong();
      std::size_t n = 0;
      bool too_long = false;
      if (!read_string(f_.str[k], kMaxIdLength, n, too_long)) return false;
      if (n == 0 || too_long) return field_error(k, "must have 1 to 64 characters");
      f_.len[k] = static_cast<std::uint8_t>(n);
    } else if (c == '-' || is_digit(c)) {
      if (want != Kind::Number) return wrong();
      double v;
      if (!number(&v)) return false;
      if (!std::isfinite(v)) return field_error(k, "is out of range");
      f_.num[k] = v;
    } else if (c == 't' || c == 'f') {
      if (want != Kind::Bool) return wrong();
      const bool v = c == 't';
      if (!literal(v ? "true" : "false")) return false;
      f_.flag = v;
    } else if (c == 'n') {
      if (!literal("null")) return false;
      return field_error(k, "is null");
    } else if (c == '{' || c == '[') {
      return wrong();
    } else {
      return syntax("expected a value");
    }
    f_.have |= 1u << k;
    return true;
  }

  bool literal(const char* word) {
    const std::size_t n = std::strlen(word);
    if (static_cast<std::size_t>(end_ - p_) < n || std::memcmp(p_, word, n) != 0) return syntax("invalid literal");
    p_ += n;
    return true;
  }

  // -?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?; out == nullptr only validates. The grammar
  // is checked here (JSON's is stricter than from_chars': no "1.", ".5", "+1", "01"); the value
  // comes from fast_float (Lemire; Debian's libfast-float-dev), correctly rounded like
  // std::from_chars, at a fraction of libstdc++'s cost (its strtod-based path was the largest
  // part of reading a recording).
  bool number(double* out) {
    if (out && fast_number(out)) return true;
    const char* q = p_;   // a local: the member would be stored back on every digit
    const char* start = q;
    if (*q == '-') ++q;
    const auto digits = [&] { while (q < end_ && is_digit(*q)) ++q; };
    if (q == end_) return syntax_at(q, "invalid number");
    if (*q == '0') {
      ++q;
    } else if (is_digit(*q)) {
      digits();
    } else {
      return syntax_at(q, "invalid number");
    }
    if (q < end_ && *q == '.') {
      ++q;
      if (q == end_ || !is_digit(*q)) return syntax_at(q, "invalid number");
      digits();
    }
    if (q < end_ && (*q == 'e' || *q == 'E')) {
      ++q;
      if (q < end_ && (*q == '+' || *q == '-')) ++q;
      if (q == end_ || !is_digit(*q)) return syntax_at(q, "invalid number");
      digits();
    }
    p_ = q;
    if (!out) return true;
    // Overflow reads as an infinity (the caller reports the field as out of range); underflow as
    // a signed zero, as strtod-based JSON parsers do.
    const auto r = fast_float::from_chars(start, p_, *out);
    if (r.ec != std::errc() || r.ptr != p_) return syntax("invalid number");
    return true;
  }

  // One pass for the usual number instead of a grammar check and fast_float's own scan:
  // fast_float scans and converts it, then only the places where its grammar is wider than
  // JSON's are checked: the integer part (missing, as in ".5", "-inf" and "nan", or with a
  // leading zero), a '.' without a digit after it, and an exponent without digits, which
  // fast_float leaves unread (its 'e' is the next byte). Anything in doubt returns false and
  // number() reads the number the strict way, so values and error messages are unchanged.
  bool fast_number(double* out) {
    const auto r = fast_float::from_chars(p_, end_, *out);
    if (r.ec != std::errc()) return false;
    const char* q = p_ + (*p_ == '-' ? 1 : 0);
    if (q == r.ptr || !is_digit(*q)) return false;
    if (*q == '0') {
      if (++q < r.ptr && is_digit(*q)) return false;
    } else {
      while (q < r.ptr && is_digit(*q)) ++q;
    }
    if (q < r.ptr && *q == '.' && (q + 1 == r.ptr || !is_digit(q[1]))) return false;
    if (r.ptr < end_ && (*r.ptr == 'e' || *r.ptr == 'E')) return false;
    p_ = r.ptr;
    return true;
  }

  // p_ at the opening quote. Decodes into out (capacity cap; too_long set past it) or, with
  // out == nullptr, only validates.
  bool read_string(char* out, std::size_t cap, std::size_t& n, bool& too_long) {
    ++p_;
    const auto put = [&](char ch) {
      if (!out) return;
      if (n < cap) out[n++] = ch;
      else too_long = true;
    };
    while (p_ < end_) {
      // A run of plain ASCII (no quote, backslash or control character), copied as it is
      // scanned: the strings are ids of a few bytes, for which a memcpy call cost more than the copy.
      const char* run = p_;
      if (out) {
        for (; run < end_ && is_plain(*run); ++run) {
          if (n < cap) out[n++] = *run;
          else too_long = true;
        }
      } else {
        while (run < end_ && is_plain(*run)) ++run;
      }
      if (run != p_) {
        p_ = run;
        if (p_ == end_) break;
      }
      const auto c = static_cast<unsigned char>(*p_);
      if (c == '"') {
        ++p_;
        return true;
      }
      if (c < 0x20) return syntax("control character in a string (must be escaped)");
      if (c == '\\') {
        if (!escape(put)) return false;
        continue;
      }
      if (c < 0x80) {
        put(static_cast<char>(c));
        ++p_;
        continue;
      }
      const int len = utf8_length();
      if (len == 0) return syntax("invalid UTF-8 in a string");
      for (int i = 0; i < len; ++i) put(p_[i]);
      p_ += len;
    }
    return syntax("unterminated string");
  }

  template <class Put>
  bool escape(Put& put) {
    ++p_;
    if (p_ == end_) return syntax("unterminated string");
    const char e = *p_++;
    switch (e) {
      case '"': put('"'); return true;
      case '\\': put('\\'); return true;
      case '/': put('/'); return true;
      case 'b': put('\b'); return true;
      case 'f': put('\f'); return true;
      case 'n': put('\n'); return true;
      case 'r': put('\r'); return true;
      case 't': put('\t'); return true;
      case 'u': break;
      default: return syntax("invalid escape in a string");
    }
    std::uint32_t cp = 0;
    if (!hex4(cp)) return false;
    if (cp >= 0xDC00 && cp <= 0xDFFF) return syntax("invalid \\u escape: unpaired low surrogate");
    if (cp >= 0xD800 && cp <= 0xDBFF) {
      std::uint32_t lo = 0;
      if (end_ - p_ < 2 || p_[0] != '\\' || p_[1] != 'u') return syntax("invalid \\u escape: unpaired high surrogate");
      p_ += 2;
      if (!hex4(lo)) return false;
      if (lo < 0xDC00 || lo > 0xDFFF) return syntax("invalid \\u escape: unpaired high surrogate");
      cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
    }
    if (cp < 0x80) {
      put(static_cast<char>(cp));
    } else if (cp < 0x800) {
      put(static_cast<char>(0xC0 | (cp >> 6)));
      put(static_cast<char>(0x80 | (cp & 0x3F)));
    } else if (cp < 0x10000) {
      put(static_cast<char>(0xE0 | (cp >> 12)));
      put(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
      put(static_cast<char>(0x80 | (cp & 0x3F)));
    } else {
      put(static_cast<char>(0xF0 | (cp >> 18)));
      put(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
      put(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
      put(static_cast<char>(0x80 | (cp & 0x3F)));
    }
    return true;
  }

  bool hex4(std::uint32_t& cp) {
    if (end_ - p_ < 4) return syntax("invalid \\u escape: needs 4 hex digits");
    cp = 0;
    for (int i = 0; i < 4; ++i) {
      const int h = hex_value(p_[i]);
      if (h < 0) return syntax("invalid \\u escape: needs 4 hex digits");
      cp = cp << 4 | static_cast<std::uint32_t>(h);
    }
    p_ += 4;
    return true;
  }

  // Length of the well-formed UTF-8 sequence at p_ (no overlongs, surrogates or > U+10FFFF), or 0.
  int utf8_length() const {
    const auto b = [&](int i) { return static_cast<unsigned char>(p_[i]); };
    const auto cont = [&](int i) { return p_ + i < end_ && (b(i) & 0xC0) == 0x80; };
    const unsigned char c = b(0);
    if (c >= 0xC2 && c <= 0xDF) return cont(1) ? 2 : 0;
    if (c >= 0xE0 && c <= 0xEF) {
      if (!cont(1) || !cont(2)) return 0;
      if (c == 0xE0 && b(1) < 0xA0) return 0;   // overlong
      if (c == 0xED && b(1) > 0x9F) return 0;   // surrogate
      return 3;
    }
    if (c >= 0xF0 && c <= 0xF4) {
      if (!cont(1) || !cont(2) || !cont(3)) return 0;
      if (c == 0xF0 && b(1) < 0x90) return 0;   // overlong
      if (c == 0xF4 && b(1) > 0x8F) return 0;   // > U+10FFFF
      return 4;
    }
    return 0;
  }

  // Any JSON value, validated and discarded; containers without recursion (bounded depth).
  bool skip_value() {
    bool in_object[kMaxDepth];
    int depth = 0;
    for (;;) {
      // A value is expected at p_.
      if (p_ == end_) return syntax("expected a value");
      const char c = *p_;
      std::size_t n = 0;
      bool long_flag = false;
      if (c == '{' || c == '[') {
        if (depth == kMaxDepth) return fail("fields nested deeper than " + std::to_string(kMaxDepth) + " levels");
        in_object[depth++] = c == '{';
        ++p_;
        ws();
        if (p_ < end_ && *p_ == (c == '{' ? '}' : ']')) {
          ++p_;
          --depth;
        } else {
          if (c == '{' && !object_key()) return false;
          continue;
        }
      } else if (c == '"') {
        if (!read_string(nullptr, 0, n, long_flag)) return false;
      } else if (c == '-' || is_digit(c)) {
        if (!number(nullptr)) return false;
      } else if (c == 't') {
        if (!literal("true")) return false;
      } else if (c == 'f') {
        if (!literal("false")) return false;
      } else if (c == 'n') {
        if (!literal("null")) return false;
      } else {
        return syntax("expected a value");
      }
      // After a value: close containers or move to the next element.
      for (;;) {
        if (depth == 0) return true;
        ws();
        if (p_ == end_) return syntax("unterminated array or object");
        const bool obj = in_object[depth - 1];
        if (*p_ == ',') {
          ++p_;
          ws();
          if (obj && !object_key()) return false;
          break;
        }
        if (*p_ == (obj ? '}' : ']')) {
          ++p_;
          --depth;
          continue;
        }
        return syntax(obj ? "expected ',' or '}'" : "expected ',' or ']'");
      }
    }
  }

  // Inside a skipped object: "key" ws ':' ws.
  bool object_key() {
    if (p_ == end_ || *p_ != '"') return syntax("expected a string key");
    std::size_t n = 0;
    bool long_flag = false;
    if (!read_string(nullptr, 0, n, long_flag)) return false;
    ws();
    if (p_ == end_ || *p_ != ':') return syntax("expected ':'");
    ++p_;
    ws();
    return true;
  }

  const char* begin_;
  const char* p_;
  const char* end_;
  LineFields& f_;
};

}  // namespace

struct JsonlReader::Fields : LineFields {};

JsonlReader::JsonlReader(JsonlErrorSink on_error, std::size_t max_line)
    : on_error_(std::move(on_error)), max_line_(max_line), fields_(new Fields) {
  line_.reserve(max_line_);
}

JsonlReader::~JsonlReader() = default;

void JsonlReader::feed(const std::uint8_t* data, std::size_t size, const MeasurementSink& sink) {
  counters_.bytes += size;
  const char* p = reinterpret_cast<const char*>(data);
  const char* end = p + size;
  while (p < end) {
    const char* nl = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
    const char* stop = nl ? nl : end;
    const std::size_t n = static_cast<std::size_t>(stop - p);
    if (nl && line_.empty() && !overflow_ && n <= max_line_) {
      end_line(std::string_view(p, n), sink);   // a whole line in the chunk: parsed in place
      p = nl + 1;
      continue;
    }
    if (!overflow_) {
      if (line_.size() + n <= max_line_) {
        line_.append(p, n);
      } else {
        overflow_ = true;
        line_.clear();
      }
    }
    p = stop;
    if (nl) {
      end_line(line_, sink);
      ++p;
    }
  }
}

void JsonlReader::finish(const MeasurementSink& sink) {
  if (overflow_ || !line_.empty()) end_line(line_, sink);
  flush_group(sink);
}

void JsonlReader::input_paused(const MeasurementSink& sink) {
  if (line_.empty() && !overflow_) flush_group(sink);
}

void JsonlReader::end_line(std::string_view v, const MeasurementSink& sink) {
  ++line_no_;
  if (overflow_) {
    malformed("line longer than " + std::to_string(max_line_) + " bytes");
  } else {
    if (!v.empty() && v.back() == '\r') v.remove_suffix(1);
    if (v.find_first_not_of(" \t") != std::string_view::npos) parse_line(v, sink);
  }
  line_.clear();
  overflow_ = false;
}

void JsonlReader::malformed(std::string message) {
  ++counters_.bad_frames;
  last_error_.line = line_no_;
  last_error_.message = std::move(message);
  if (on_error_) on_error_(last_error_);
}

void JsonlReader::emit(const Measurement& m, const MeasurementSink& sink) {
  ++counters_.messages;
  sink(m);
}

void JsonlReader::flush_group(const MeasurementSink& sink) {
  if (!have_group_) return;
  have_group_ = false;
  emit(group_, sink);
}

void JsonlReader::parse_line(std::string_view line, const MeasurementSink& sink) {
  Fields& f = *fields_;
  f.have = 0;
  f.error.clear();
  if (!LineParser(line, f).parse()) {
    malformed(f.error.empty() ? "invalid JSON" : f.error);
    return;
  }
  if (!f.has(kType)) {
    malformed("missing field \"type\"");
    return;
  }
  const auto require = [&](std::initializer_list<int> keys) {
    for (int k : keys) {
      if (!f.has(k)) {
        std::string message(1, '"');
        message.append(f.sv(kType)).append("\" line is missing field \"").append(kKeyNames[k]).append("\"");
        malformed(std::move(message));
        return false;
      }
    }
    return true;
  };
  const std::string_view type = f.sv(kType);
  if (type == "range") {
    if (!require({kT, kTag, kAnchor, kD})) return;
    const double t = f.num[kT];
    const bool raw = f.has(kRaw) && f.flag;
    bool joins = have_group_ && group_.t == t && group_.tag == f.sv(kTag) && group_.raw == raw &&
                 group_.n < fusion::kMaxAnchors;
    for (int i = 0; joins && i < group_.n; ++i) joins = group_.ranges[i].anchor != f.sv(kAnchor);
    if (!joins) {
      flush_group(sink);
      have_group_ = true;
      group_.t = t;
      group_.tag = f.sv(kTag);
      group_.raw = raw;
      group_.n = 0;
    }
    AnchorRange& r = group_.ranges[group_.n++];
    r.anchor = f.sv(kAnchor);
    r.d = f.num[kD];
    r.rssi = f.has(kRssi) ? f.num[kRssi] : kNaN;
    r.fp_rssi = f.has(kFpRssi) ? f.num[kFpRssi] : kNaN;
    return;
  }
  if (type == "imu") {
    if (!require({kT, kTag, kAx, kAy, kAz, kGx, kGy, kGz})) return;
    ImuReport m;
    m.t = f.num[kT];
    m.tag = f.sv(kTag);
    m.acc = Vec3(f.num[kAx], f.num[kAy], f.num[kAz]);
    m.gyro = Vec3(f.num[kGx], f.num[kGy], f.num[kGz]);
    flush_group(sink);
    emit(m, sink);
  } else if (type == "truth") {
    if (!require({kT, kTag, kX, kY, kZ})) return;
    TruthPosition m;
    m.t = f.num[kT];
    m.tag = f.sv(kTag);
    m.p = Vec3(f.num[kX], f.num[kY], f.num[kZ]);
    flush_group(sink);
    emit(m, sink);
  } else if (type == "anchor") {
    if (!require({kId, kX, kY, kZ})) return;
    AnchorPosition m;
    m.id = f.sv(kId);
    m.p = Vec3(f.num[kX], f.num[kY], f.num[kZ]);
    flush_group(sink);
    emit(m, sink);
  } else if (type == "anchor_range") {
    if (!require({kT, kFrom, kTo, kD})) return;
    InterAnchorRange m;
    m.t = f.num[kT];
    m.from = f.sv(kFrom);
    m.to = f.sv(kTo);
    m.d = f.num[kD];
    flush_group(sink);
    emit(m, sink);
  } else {
    ++counters_.ignored;   // a line type from a newer writer: skipped without complaint
  }
}

bool read_jsonl_file(const std::string& path, const MeasurementSink& sink, JsonlReader& reader,
                     std::string* error) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) {
    if (error) *error = "cannot open " + path;
    return false;
  }
  static constexpr std::size_t kChunk = 64 * 1024;
  std::unique_ptr<std::uint8_t[]> buf(new std::uint8_t[kChunk]);
  std::size_t n;
  while ((n = std::fread(buf.get(), 1, kChunk, file)) > 0) reader.feed(buf.get(), n, sink);
  const bool failed = std::ferror(file) != 0;
  std::fclose(file);
  reader.finish(sink);
  if (failed) {
    if (error) *error = "read error on " + path;
    return false;
  }
  return true;
}

}  // namespace uwbfuse::drivers
