#pragma once
// Query-parameter validation for /api/v1/fixes and /api/v1/fixes.csv. Every parameter is checked;
// a bad one yields the parameter's name and a message saying what is accepted.
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>

#include "server/http/rest_types.h"
#include "server/store/fix_select.h"

namespace uwbfuse::server::api {

inline constexpr int kDefaultFixLimit = 1000;
inline constexpr int kMaxFixLimit = 10000;

struct ParamError {
  std::string parameter;
  std::string message;
};

struct FixParams {
  store::FixFilter filter;
  std::optional<store::FixKey> after;   // from `cursor`
  int limit = kDefaultFixLimit;
};

// `with_limit`: whether `limit` is accepted (fixes) or refused (fixes.csv streams everything).
// Returns the error, or nullopt with `out` filled.
std::optional<ParamError> parse_fix_params(const HttpRequest& req, bool with_limit, FixParams& out);

// Unknown or repeated parameters are errors too (a typo must not silently widen a selection).
std::optional<ParamError> check_known_params(const HttpRequest& req, std::initializer_list<std::string_view> known);

// Positive integer id (run=, ...), at most 2^53 so it survives JSON clients.
std::optional<std::int64_t> parse_positive_id(std::string_view s);

// The pieces parse_fix_params is made of, for other paged reads (zone events). Each reads its
// parameter(s) if present and leaves `out` alone otherwise.
std::optional<ParamError> parse_tag_param(const HttpRequest& req, const char* name, std::optional<std::string>& out);
std::optional<ParamError> parse_time_range(const HttpRequest& req, std::optional<std::int64_t>& from_ts,
                                           std::optional<std::int64_t>& to_ts);
std::optional<ParamError> parse_limit_param(const HttpRequest& req, int& out);
std::optional<ParamError> parse_cursor_param(const HttpRequest& req, std::optional<store::FixKey>& out);

// The opaque cursor: "<ts>_<id>" of the last row of the previous page.
std::string encode_cursor(const store::FixKey& key);
std::optional<store::FixKey> decode_cursor(std::string_view s);

}  // namespace uwbfuse::server::api
