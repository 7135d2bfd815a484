#pragma once
// What the server answers, decided without I/O (as handle_request in Beast's advanced_server):
// from a request's header or the whole request and the server's state, the answer or the action.
// HttpSession only reads, writes, times out and closes; the unit tests call these directly.
// Refusals are counted in ServerState and logged here, beside the decision.
#include <boost/beast/core/error.hpp>
#include <boost/beast/http/empty_body.hpp>
#include <boost/beast/http/file_body.hpp>
#include <boost/beast/http/message.hpp>
#include <boost/beast/http/parser.hpp>
#include <boost/beast/http/string_body.hpp>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "server/http/rest_types.h"
#include "server/http/stream_filter.h"

namespace uwbfuse::server::http {

struct ServerState;
class StaticFiles;

using Request = boost::beast::http::request<boost::beast::http::string_body>;
using RequestParser = boost::beast::http::request_parser<boost::beast::http::string_body>;
using StringReply = boost::beast::http::response<boost::beast::http::string_body>;
// A complete answer, ready to write.
using Reply = std::variant<StringReply, boost::beast::http::response<boost::beast::http::empty_body>,
                           boost::beast::http::response<boost::beast::http::file_body>>;
using ExtraHeaders = std::vector<std::pair<std::string, std::string>>;

inline constexpr std::string_view kStreamPath = "/api/v1/stream";

// The JSON error answer of docs/api.md. `req` null (the request could not be parsed): HTTP/1.1,
// and the connection closes after it, since the rest of the stream cannot be trusted.
StringReply error_reply(const Request* req, unsigned status, std::string_view code, std::string_view message,
                        const ExtraHeaders& extra = {});

// A REST handler's buffered answer as sent (a HEAD gets the GET's Content-Length, no body). A
// streamed answer (next_chunk set) goes to a ChunkedWriter instead.
StringReply rest_reply(unsigned version, bool keep_alive, bool head, HttpResponse&& res);

// --- While reading ---------------------------------------------------------------------------

// The header decides the body's limit and whether the body may be received at all.
struct HeaderVerdict {
  std::size_t body_limit = 0;
  std::optional<StringReply> refused;  // answer this, then close (413, 429, 503): the body was not read
  // Held while a large body (a floor plan) is read and answered (ServerState::large_bodies).
  std::shared_ptr<void> large_body;
  // Held while an upload is read and handled (ServerState::uploads).
  std::shared_ptr<void> upload;
};
// The largest body any route accepts: the parser's limit until the header is known.
std::size_t max_body_limit(const ServerState& state);
// `content_length`: the header's, if it has one (a chunked body counts against the limit as it comes).
HeaderVerdict admit_header(const Request& head, std::optional<std::uint64_t> content_length, ServerState& state,
                           const std::string& remote);

// The read failed (too large, malformed, timed out, closed): the answer to send before closing,
// or none (close without one: nobody to answer). Counts bad requests and slow senders.
std::optional<StringReply> read_error_reply(boost::beast::error_code ec, const RequestParser& parser, ServerState& state,
                                            const std::string& remote);

// The per-address request rate: the 429 when `remote` is over it.
std::optional<StringReply> rate_limit_reply(const Request& req, ServerState& state, const std::string& remote);

// --- Routing -----------------------------------------------------------------------------------

// To a REST worker: the handler's answer is rest_reply'd (or streamed).
struct ServeRest {
  HttpRequest request;
};
// WebSocket upgrade of /api/v1/stream whose Origin is allowed: a REST worker checks the token
// (`auth`, when the server has an authorizer), then upgrade_refusal decides.
struct StreamUpgrade {
  std::optional<StreamFilter> filter;  // empty: `filter_error` says why
  FilterError filter_error;
  HttpRequest auth;
};
using Route = std::variant<Reply, ServeRest, StreamUpgrade>;

// A complete request (the rate limit already passed). Moves the body out of `req` for REST.
Route route(Request& req, ServerState& state, const std::string& remote);

// GET/HEAD of a file under the web root: 200 (file, or its length alone for HEAD), 304 when the
// client's ETag matches, 400/404/405 otherwise.
Reply static_reply(const Request& req, const std::string& path, const StaticFiles& files);

// After the token check: the answer instead of the upgrade (the refusal, a bad subscription), or
// none: the stream may open.
std::optional<StringReply> upgrade_refusal(const Request& req, StreamGrant& grant, const StreamUpgrade& upgrade,
                                           ServerState& state, const std::string& remote);

// The REST workers' queue is full: 503 with Retry-After.
StringReply rest_busy_reply(const Request& req, const ServerState& state, const std::string& remote);
StringReply upgrade_busy_reply(const Request& req);

// --- On a REST worker --------------------------------------------------------------------------

// Runs the REST handler: an exception becomes a 500 (counted in handler_errors); the answer's
// status is logged (401/403/5xx as warnings or errors).
HttpResponse call_handler(ServerState& state, const HttpRequest& req, const std::string& remote);
// Runs the stream's token check: an exception becomes a refusal with 500.
StreamGrant call_authorizer(ServerState& state, const HttpRequest& req);

// --- TLS ---------------------------------------------------------------------------------------

// Plain HTTP on the TLS port: the whole answer (one plain 400 saying what to use instead),
// counted and logged. Nothing else is served unencrypted, as tokens would cross in clear.
std::string_view plain_on_tls_reply(ServerState& state, const std::string& remote);

}  // namespace uwbfuse::server::http
