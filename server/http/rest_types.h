#pragma once
// The seam between the network layer (http/) and the REST handlers (api/): a parsed request in,
// a response out. The network layer owns sockets, limits and timeouts; handlers own meaning.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace uwbfuse::server {

// The one route whose request body may exceed the server's --max-body-bytes: a floor plan image
// (PUT /api/v1/floorplan) is a photo or a scan, megabytes where every other body is a few KiB.
inline constexpr std::string_view kFloorplanPath = "/api/v1/floorplan";
inline constexpr std::size_t kFloorplanMaxBytes = 20u << 20;  // 20 MiB

struct HttpRequest {
  std::string method;         // "GET", "PUT", ...
  std::string path;           // decoded path, without the query: "/api/v1/fixes"
  std::vector<std::pair<std::string, std::string>> query;  // decoded, in order
  std::string authorization;  // the Authorization header, verbatim ("" if absent)
  std::string body;
  std::string content_type;   // the Content-Type header, verbatim ("" if absent)
  std::string if_none_match;  // the If-None-Match header, verbatim ("" if absent)

  // First value of a query parameter, or nullptr.
  const std::string* param(std::string_view name) const {
    for (const auto& [k, v] : query)
      if (k == name) return &v;
    return nullptr;
  }
};

struct HttpResponse {
  unsigned status = 200;
  std::string content_type = "application/json";
  std::vector<std::pair<std::string, std::string>> headers;  // extra headers
  std::string body;
  // For streamed bodies (CSV export): when set, the network layer sends `body` first and then
  // calls `next_chunk` until it returns false, sending each chunk as it comes (chunked encoding),
  // so a large export is never held in memory. The callback appends to `out` (cleared by the
  // caller before each call).
  std::function<bool(std::string& out)> next_chunk;
};

using RestHandler = std::function<HttpResponse(const HttpRequest&)>;

// The verdict on a WebSocket upgrade: `refused` holds the answer to send instead (401/403);
// otherwise the stream may open, and `token_id` names the token it opened on (0: none was sent),
// so that the stream can be ended when that token is revoked.
struct StreamGrant {
  std::optional<HttpResponse> refused;
  std::int64_t token_id = 0;
};

}  // namespace uwbfuse::server
