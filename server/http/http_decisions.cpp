#include "server/http/http_decisions.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include <boost/beast/core/string.hpp>
#include <boost/beast/websocket/rfc6455.hpp>

#include "server/http/beast_string.h"
#include "server/http/request_target.h"
#include "server/http/response_headers.h"
#include "server/http/rest_bridge.h"
#include "server/http/server_state.h"
#include "server/http/static_files.h"
#include "server/log/logger.h"

namespace uwbfuse::server::http {
namespace beast = boost::beast;
namespace bh = beast::http;

namespace {

// REST paths: the API, and /metrics where Prometheus looks by default.
bool is_api_path(std::string_view path) {
  return path == "/api" || path.rfind("/api/", 0) == 0 || path == "/metrics";
}

// PUT /api/v1/floorplan: the one request whose body may reach kFloorplanMaxBytes.
bool takes_floorplan(const Request& head) {
  const std::string_view target = to_std(head.target());
  return head.method() == bh::verb::put && target.substr(0, target.find('?')) == kFloorplanPath;
}

// Upload routes (files in the body): the raw target, before decoding; a target that only decodes
// to one of these gets the ordinary body limit, which errs on the safe side.
bool is_upload(const Request& head) {
  return head.method() == bh::verb::post && to_std(head.target()).rfind("/api/v1/imu/", 0) == 0;
}

// The body limit of a request, from its header: a floor plan may reach kFloorplanMaxBytes, an IMU
// upload upload_body_limit (--max-upload-bytes), everything else body_limit (--max-body-bytes).
std::size_t route_body_limit(const Request& head, const HttpServerOptions& options) {
  if (takes_floorplan(head)) return kFloorplanMaxBytes;
  if (is_upload(head)) return options.upload_body_limit;
  return options.body_limit;
}

// A weak validator from the file's size and modification time (ns): a file edited in place gets
// a new one. Empty when the time cannot be read (the file is then sent without one).
std::string static_etag(const std::filesystem::path& file, std::uint64_t size) {
  std::error_code ec;
  const auto mtime = std::filesystem::last_write_time(file, ec);
  if (ec) return {};
  char buf[64];
  std::snprintf(buf, sizeof buf, "W/\"%llx-%llx\"", static_cast<unsigned long long>(size),
                static_cast<unsigned long long>(mtime.time_since_epoch().count()));
  return buf;
}

// If-None-Match: "*" or a comma-separated list of validators; weak comparison (RFC 9110 13.1.2).
bool etag_matches(std::string_view header, std::string_view etag) {
  const auto opaque = [](std::string_view t) { return t.rfind("W/", 0) == 0 ? t.substr(2) : t; };
  std::size_t pos = 0;
  while (pos < header.size()) {
    std::size_t comma = header.find(',', pos);
    if (comma == std::string_view::npos) comma = header.size();
    std::string_view item = header.substr(pos, comma - pos);
    while (!item.empty() && (item.front() == ' ' || item.front() == '\t')) item.remove_prefix(1);
    while (!item.empty() && (item.back() == ' ' || item.back() == '\t')) item.remove_suffix(1);
    if (item == "*" || opaque(item) == opaque(etag)) return true;
    pos = comma + 1;
  }
  return false;
}

std::string status_text(unsigned status) { return std::to_string(status); }

// The request path for a log line: without the query, which may hold a `?token=` (the stream's,
// or a dashboard address someone typed), and at most 200 characters.
std::string loggable_path(beast::string_view target) {
  const std::string_view t = to_std(target);
  return std::string(t.substr(0, std::min<std::size_t>(t.find('?'), 200)));
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// 401/403/5xx from the REST handler are worth an operator's attention; the rest is routine.
void log_rest_answer(const std::string& remote, const std::string& method, const std::string& path, unsigned status) {
  if (status == 401 || status == 403)
    log::warn("auth_refused", {{"remote", remote}, {"method", method}, {"path", path}, {"status", status_text(status)}});
  else if (status == 503)  // load shed on purpose (busy: too many exports, a full queue), not a fault
    log::warn("request_busy", {{"remote", remote}, {"method", method}, {"path", path}, {"status", status_text(status)}});
  else if (status >= 500)
    log::error("request_failed", {{"remote", remote}, {"method", method}, {"path", path}, {"status", status_text(status)}});
  else
    log::debug("request", {{"remote", remote}, {"method", method}, {"path", path}, {"status", status_text(status)}});
}

HttpResponse internal_error(std::string message) {
  return HttpResponse{500, "application/json", {}, error_json("internal", message), {}};
}

}  // namespace

StringReply error_reply(const Request* req, unsigned status, std::string_view code, std::string_view message,
                        const ExtraHeaders& extra) {
  StringReply res{static_cast<bh::status>(status), req ? req->version() : 11};
  res.set(bh::field::content_type, "application/json");
  res.set(bh::field::cache_control, "no-store");
  if (status == 405) res.set(bh::field::allow, "GET, HEAD");
  for (const auto& [name, value] : extra) res.set(name, value);
  add_security_headers(res.base());
  res.keep_alive(req ? req->keep_alive() : false);
  res.body() = error_json(code, message);
  res.prepare_payload();
  if (req && req->method() == bh::verb::head) res.body().clear();
  return res;
}

StringReply rest_reply(unsigned version, bool keep_alive, bool head, HttpResponse&& res) {
  StringReply out{static_cast<bh::status>(res.status), version};
  apply_rest_head(out.base(), res);
  out.keep_alive(keep_alive);
  out.body() = std::move(res.body);
  out.prepare_payload();
  if (head) out.body().clear();  // Content-Length stays that of the GET answer
  return out;
}

std::size_t max_body_limit(const ServerState& state) {
  return std::max({state.options.body_limit, state.options.upload_body_limit, kFloorplanMaxBytes});
}

namespace {

// Malformed or over a limit: counted, logged, answered, then the connection closes.
StringReply refuse(ServerState& state, const std::string& remote, unsigned status, std::string_view code,
                   const std::string& message) {
  state.bad_requests.fetch_add(1);
  log::info("bad_request", {{"remote", remote}, {"status", status_text(status)}, {"reason", message}});
  return error_reply(nullptr, status, code, message);
}

StringReply too_large_reply(const Request& head, ServerState& state, const std::string& remote) {
  if (takes_floorplan(head))
    return refuse(state, remote, 413, "payload_too_large",
                  "floor plan image exceeds " + std::to_string(kFloorplanMaxBytes) + " bytes (20 MiB)");
  const bool upload = is_upload(head);
  return refuse(state, remote, 413, "payload_too_large",
                "request body exceeds " +
                    std::to_string(upload ? state.options.upload_body_limit : state.options.body_limit) + " bytes (" +
                    (upload ? "--max-upload-bytes" : "--max-body-bytes") + ")");
}

}  // namespace

HeaderVerdict admit_header(const Request& head, std::optional<std::uint64_t> content_length, ServerState& state,
                           const std::string& remote) {
  // The slots' releases run with the session or its REST task, both of which hold the state.
  HeaderVerdict v;
  const bool floorplan = takes_floorplan(head);
  const bool upload = is_upload(head);
  v.body_limit = route_body_limit(head, state.options);
  if (content_length && *content_length > v.body_limit) {
    v.refused = too_large_reply(head, state, remote);
    return v;
  }
  if (floorplan && (!content_length || *content_length > state.options.body_limit)) {
    // A floor plan over the ordinary limit: at most kMaxLargeBodies read or held at once (503).
    if (state.large_bodies.fetch_add(1) >= ServerState::kMaxLargeBodies) {
      state.large_bodies.fetch_sub(1);
      state.large_bodies_refused.fetch_add(1);
      log::warn("upload_busy", {{"remote", remote}, {"path", loggable_path(head.target())}});
      Request closing = head;
      closing.keep_alive(false);  // its body is still on the way: close after the answer
      v.refused = error_reply(&closing, 503, "busy",
                              std::to_string(ServerState::kMaxLargeBodies) + " large uploads are in progress; retry shortly",
                              {{"Retry-After", "2"}});
      return v;
    }
    v.large_body = std::shared_ptr<void>(nullptr, [&state](void*) { state.large_bodies.fetch_sub(1); });
  }
  if (upload) {
    // Bounds the memory of IMU uploads: each may hold upload_body_limit bytes, twice over while
    // parsed; at most max_uploads received or handled at once (429).
    if (state.uploads.fetch_add(1) >= state.options.max_uploads) {
      state.uploads.fetch_sub(1);
      state.uploads_refused.fetch_add(1);
      log::info("upload_refused", {{"remote", remote}, {"path", loggable_path(head.target())}});
      // The body was not read, so the connection cannot carry another request: close after it.
      v.refused = error_reply(nullptr, 429, "busy",
                              "another upload is being received or processed (at most " +
                                  std::to_string(state.options.max_uploads) + " at once); retry in a few seconds",
                              {{"Retry-After", "2"}});
      return v;
    }
    v.upload = std::shared_ptr<void>(nullptr, [&state](void*) { state.uploads.fetch_sub(1); });
  }
  return v;
}

std::optional<StringReply> read_error_reply(beast::error_code ec, const RequestParser& parser, ServerState& state,
                                            const std::string& remote) {
  if (ec == bh::error::end_of_stream) return std::nullopt;
  // The header is parsed when its Content-Length is refused, so the route is known here.
  if (ec == bh::error::body_limit) return too_large_reply(parser.get(), state, remote);
  if (ec == bh::error::header_limit || ec == beast::error_code(bh::error::buffer_overflow))
    return refuse(state, remote, 431, "header_too_large",
                  "request headers exceed " + std::to_string(state.options.header_limit) + " bytes (--max-header-bytes)");
  if (ec && ec.category() == bh::make_error_code(bh::error::bad_method).category())
    return refuse(state, remote, 400, "bad_request", "malformed HTTP request: " + ec.message());
  if (ec == beast::error::timeout && parser.got_some()) {
    // Beast has closed the socket already, so there is no 408 to send; the slow sender is counted.
    state.read_timeouts.fetch_add(1);
    log::info("read_timeout", {{"remote", remote}, {"timeout_s", std::to_string(state.options.read_timeout.count())}});
  }
  return std::nullopt;  // timeout, reset, cancelled by stop(): nobody to answer
}

std::optional<StringReply> rate_limit_reply(const Request& req, ServerState& state, const std::string& remote) {
  const auto admitted = state.limiter.admit(remote);
  if (admitted.allowed) return std::nullopt;
  if (admitted.first_refusal)
    log::warn("rate_limited", {{"remote", remote}, {"path", loggable_path(req.target())},
                               {"retry_after_s", std::to_string(admitted.retry_after.count())}});
  return error_reply(&req, 429, "rate_limited",
                     "more than " + number(state.options.rate_limit) + " requests/s (burst " +
                         number(state.options.rate_burst) + ") from " + remote + "; retry after " +
                         std::to_string(admitted.retry_after.count()) + " s",
                     {{"Retry-After", std::to_string(admitted.retry_after.count())}});
}

Route route(Request& req, ServerState& state, const std::string& remote) {
  std::string why;
  auto target = parse_target(to_std(req.target()), &why);
  if (!target) return error_reply(&req, 400, "bad_request", why);

  if (target->path == kStreamPath) {
    if (!beast::websocket::is_upgrade(req))
      return error_reply(&req, 426, "upgrade_required", "/api/v1/stream is a WebSocket endpoint");
    const auto origin_it = req.find(bh::field::origin);
    const std::string_view origin = origin_it == req.end() ? std::string_view{} : to_std(origin_it->value());
    if (!state.origins.allows(origin_it == req.end() ? nullptr : &origin)) {
      state.origin_refused.fetch_add(1);
      log::warn("origin_refused", {{"remote", remote}, {"origin", origin.substr(0, 200)}});
      return error_reply(&req, 403, "forbidden_origin",
                         "WebSocket connections from origin '" + std::string(origin.substr(0, 200)) +
                             "' are not allowed; add it with --allow-origin (see docs/http.md)");
    }
    StreamUpgrade up;
    up.filter = filter_from_query(target->query, up.filter_error);
    up.auth = to_rest_request(req, std::move(*target));
    up.auth.body.clear();
    return up;
  }
  if (beast::websocket::is_upgrade(req)) return error_reply(&req, 404, "not_found", "no WebSocket endpoint at this path");

  if (is_api_path(target->path)) {
    if (!state.rest) return error_reply(&req, 404, "not_found", "no API is configured");
    return ServeRest{to_rest_request(req, std::move(*target))};
  }
  return static_reply(req, target->path, state.files);
}

Reply static_reply(const Request& req, const std::string& path, const StaticFiles& files) {
  if (req.method() != bh::verb::get && req.method() != bh::verb::head)
    return error_reply(&req, 405, "method_not_allowed", "static files accept GET and HEAD only");
  const auto found = files.resolve(path);
  if (found.status == StaticFiles::Status::bad_path) return error_reply(&req, 400, "bad_path", found.reason);
  if (found.status == StaticFiles::Status::not_found) return error_reply(&req, 404, "not_found", "no such file");

  beast::error_code ec;
  bh::file_body::value_type body;
  body.open(found.file.c_str(), beast::file_mode::scan, ec);
  if (ec) return error_reply(&req, 404, "not_found", "no such file");
  const auto size = body.size();
  const std::string etag = static_etag(found.file, size);

  auto set_head = [&](auto& res) {
    res.set(bh::field::content_type, to_beast(content_type_for(found.file.filename().string())));
    // No hashed asset names: revalidate everything so a new build is never mixed with old files;
    // the ETag makes the revalidation of an unchanged file a 304 without its body.
    res.set(bh::field::cache_control, "no-cache");
    if (!etag.empty()) res.set(bh::field::etag, etag);
    add_security_headers(res.base());
    res.keep_alive(req.keep_alive());
  };
  if (!etag.empty() && etag_matches(to_std(req[bh::field::if_none_match]), etag)) {
    bh::response<bh::empty_body> res{bh::status::not_modified, req.version()};
    set_head(res);
    return res;
  }
  if (req.method() == bh::verb::head) {
    bh::response<bh::empty_body> res{bh::status::ok, req.version()};
    set_head(res);
    res.content_length(size);
    return res;
  }
  bh::response<bh::file_body> res{std::piecewise_construct, std::make_tuple(std::move(body)),
                                   std::make_tuple(bh::status::ok, req.version())};
  set_head(res);
  res.content_length(size);
  return res;
}

std::optional<StringReply> upgrade_refusal(const Request& req, StreamGrant& grant, const StreamUpgrade& upgrade,
                                           ServerState& state, const std::string& remote) {
  if (auto& refused = grant.refused) {
    state.stream_auth_refused.fetch_add(1);
    log::warn("auth_refused", {{"remote", remote}, {"method", "GET"}, {"path", std::string(kStreamPath)},
                               {"status", status_text(refused->status)}});
    return rest_reply(req.version(), req.keep_alive(), false, std::move(*refused));
  }
  if (!upgrade.filter)
    return error_reply(&req, 400, "bad_parameter",
                       upgrade.filter_error.message + " (parameter: " + upgrade.filter_error.parameter + ")");
  return std::nullopt;
}

StringReply rest_busy_reply(const Request& req, const ServerState& state, const std::string& remote) {
  log::warn("rest_queue_full", {{"remote", remote}, {"path", loggable_path(req.target())}});
  return error_reply(&req, 503, "busy",
                     "more than " + std::to_string(state.options.rest_queue_limit) +
                         " requests are waiting for the database; retry after 1 s",
                     {{"Retry-After", "1"}});
}

StringReply upgrade_busy_reply(const Request& req) {
  return error_reply(&req, 503, "busy", "too many requests waiting for the database; retry shortly", {{"Retry-After", "1"}});
}

HttpResponse call_handler(ServerState& state, const HttpRequest& req, const std::string& remote) {
  HttpResponse res;
  try {
    res = state.rest(req);
  } catch (const std::exception& e) {
    state.handler_errors.fetch_add(1);
    res = internal_error(std::string("request handler failed: ") + e.what());
  } catch (...) {
    state.handler_errors.fetch_add(1);
    res = internal_error("request handler failed");
  }
  log_rest_answer(remote, req.method, req.path, res.status);
  return res;
}

StreamGrant call_authorizer(ServerState& state, const HttpRequest& req) {
  StreamGrant verdict;
  try {
    verdict = state.authorize_stream(req);
  } catch (const std::exception& e) {
    verdict.refused = internal_error(std::string("token check failed: ") + e.what());
  }
  return verdict;
}

std::string_view plain_on_tls_reply(ServerState& state, const std::string& remote) {
  static const std::string kBody =
      R"json({"error":{"code":"tls_required","message":"this port speaks HTTPS only: use https:// (and wss:// for the stream)"}})json";
  static const std::string kAnswer = "HTTP/1.1 400 Bad Request\r\nContent-Type: application/json\r\nConnection: close\r\n"
                                     "Content-Length: " + std::to_string(kBody.size()) + "\r\n\r\n" + kBody;
  state.tls_handshake_failures.fetch_add(1);
  log::info("tls_required", {{"remote", remote}});
  return kAnswer;
}

}  // namespace uwbfuse::server::http
