#include "server/api/fix_params.h"

#include <charconv>

#include "server/api/time_param.h"
#include "server/api/fix_json.h"
#include "server/text/utf8.h"

namespace uwbfuse::server::api {
namespace {

std::optional<std::int64_t> parse_i64(std::string_view s) {
  if (s.empty() || s[0] == '+') return std::nullopt;
  std::int64_t v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

std::string join(std::initializer_list<std::string_view> names) {
  std::string out;
  for (auto n : names) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out;
}

}  // namespace

std::optional<std::int64_t> parse_positive_id(std::string_view s) {
  const auto v = parse_i64(s);
  if (!v || *v < 1 || *v > (std::int64_t{1} << 53)) return std::nullopt;
  return v;
}

std::string encode_cursor(const store::FixKey& key) {
  return std::to_string(key.ts) + "_" + std::to_string(key.id);
}

std::optional<store::FixKey> decode_cursor(std::string_view s) {
  const auto sep = s.find('_');
  if (sep == std::string_view::npos) return std::nullopt;
  const auto ts = parse_i64(s.substr(0, sep));
  const auto id = parse_i64(s.substr(sep + 1));
  if (!ts || !id || *id < 0) return std::nullopt;
  return store::FixKey{*ts, *id};
}

std::optional<ParamError> check_known_params(const HttpRequest& req, std::initializer_list<std::string_view> known) {
  for (std::size_t i = 0; i < req.query.size(); ++i) {
    const std::string& name = req.query[i].first;
    bool ok = false;
    for (auto k : known) ok = ok || name == k;
    if (!ok)
      return ParamError{name, "unknown parameter '" + name + "'; accepted: " +
                                  (known.size() ? join(known) : std::string("none"))};
    for (std::size_t j = 0; j < i; ++j)
      if (req.query[j].first == name) return ParamError{name, "parameter '" + name + "' given more than once"};
  }
  return std::nullopt;
}

std::optional<ParamError> parse_tag_param(const HttpRequest& req, const char* name, std::optional<std::string>& out) {
  const auto* tag = req.param(name);
  if (!tag) return std::nullopt;
  const std::string n(name);
  if (tag->empty() || text::utf8_characters(*tag) > 64)
    return ParamError{n, n + " must be 1..64 characters, e.g. " + n + (n == "tag" ? "=T0" : "=dock")};
  for (unsigned char c : *tag)
    if (c < 0x20 || c == 0x7f) return ParamError{n, n + " must not contain control characters"};
  out = *tag;
  return std::nullopt;
}

std::optional<ParamError> parse_time_range(const HttpRequest& req, std::optional<std::int64_t>& from_ts,
                                           std::optional<std::int64_t>& to_ts) {
  for (const char* name : {"from", "to"}) {
    if (const auto* v = req.param(name)) {
      const auto t = parse_time_param(*v);
      if (!t.ms) return ParamError{name, std::string(name) + " '" + *v + "': " + t.error};
      (std::string_view(name) == "from" ? from_ts : to_ts) = t.ms;
    }
  }
  if (from_ts && to_ts && *from_ts > *to_ts) return ParamError{"from", "from is later than to"};
  return std::nullopt;
}

std::optional<ParamError> parse_limit_param(const HttpRequest& req, int& out) {
  if (const auto* lim = req.param("limit")) {
    const auto v = parse_i64(*lim);
    if (!v || *v < 1 || *v > kMaxFixLimit)
      return ParamError{"limit", "limit must be an integer 1.." + std::to_string(kMaxFixLimit) + ", got '" + *lim + "'"};
    out = static_cast<int>(*v);
  }
  return std::nullopt;
}

std::optional<ParamError> parse_cursor_param(const HttpRequest& req, std::optional<store::FixKey>& out) {
  if (const auto* cur = req.param("cursor")) {
    out = decode_cursor(*cur);
    if (!out) return ParamError{"cursor", "cursor must be the next_cursor value of a previous page"};
  }
  return std::nullopt;
}

std::optional<ParamError> parse_fix_params(const HttpRequest& req, bool with_limit, FixParams& out) {
  auto known = with_limit ? check_known_params(req, {"tag", "source", "run", "from", "to", "limit", "cursor"})
                                : check_known_params(req, {"tag", "source", "run", "from", "to", "cursor"});
  if (known) {
    if (!with_limit && known->parameter == "limit")
      known->message = "limit does not apply to fixes.csv, which streams every matching fix; "
                       "use from/to or cursor to narrow it";
    return known;
  }
  out = FixParams{};
  if (auto e = parse_tag_param(req, "tag", out.filter.tag)) return e;
  if (const auto* src = req.param("source")) {
    out.filter.source = parse_fix_source(*src);
    if (!out.filter.source) return ParamError{"source", "source must be 'uwb' or 'fused', got '" + *src + "'"};
  }
  if (const auto* run = req.param("run")) {
    out.filter.run = parse_positive_id(*run);
    if (!out.filter.run) return ParamError{"run", "run must be a positive integer run id, got '" + *run + "'"};
  }
  if (auto e = parse_time_range(req, out.filter.from_ts, out.filter.to_ts)) return e;
  if (with_limit)
    if (auto e = parse_limit_param(req, out.limit)) return e;
  if (auto e = parse_cursor_param(req, out.after)) return e;
  return std::nullopt;
}

}  // namespace uwbfuse::server::api
