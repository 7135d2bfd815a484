#include "server/http/http_session.h"

#include <algorithm>
#include <filesystem>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core/bind_handler.hpp>
#include <boost/beast/core/detect_ssl.hpp>
#include <boost/beast/core/string.hpp>
#include <boost/beast/http/chunk_encode.hpp>
#include <boost/beast/http/file_body.hpp>
#include <boost/beast/http/read.hpp>
#include <boost/beast/http/write.hpp>
#include <boost/beast/websocket/rfc6455.hpp>

#include "server/http/beast_string.h"
#include "server/http/request_target.h"
#include "server/http/response_headers.h"
#include "server/http/rest_bridge.h"
#include "server/http/server_state.h"
#include "server/http/stream_filter.h"
#include "server/http/websocket_session.h"
#include "server/log/logger.h"

namespace uwbfuse::server::http {
namespace beast = boost::beast;
namespace bh = beast::http;
namespace net = boost::asio;

namespace {

constexpr std::string_view kStreamPath = "/api/v1/stream";
// Chunks are gathered to about this size so a handler producing one line per call does not cost
// one socket write per line.
constexpr std::size_t kChunkTarget = 64 * 1024;
// next_chunk calls per write at most, so a handler returning empty pieces cannot spin the strand.
constexpr int kCallsPerChunk = 4096;
constexpr std::size_t kDrainLimit = 1 << 20;
constexpr std::chrono::seconds kDrainTimeout{1};

// REST paths: the API, and /metrics where Prometheus looks by default.
bool is_api_path(std::string_view path) {
  return path == "/api" || path.rfind("/api/", 0) == 0 || path == "/metrics";
}

// PUT /api/v1/floorplan: the one request whose body may reach kFloorplanMaxBytes.
template <class Header>
bool takes_floorplan(const Header& head) {
  const std::string_view target = to_std(head.target());
  return head.method() == bh::verb::put && target.substr(0, target.find('?')) == kFloorplanPath;
}

// Upload routes (files in the body): the raw target, before decoding; a target that only decodes
// to one of these gets the ordinary body limit, which errs on the safe side.
template <class Head>
bool is_upload(const Head& head) {
  return head.method() == bh::verb::post && to_std(head.target()).rfind("/api/v1/imu/", 0) == 0;
}

// The body limit of a request, from its header: a floor plan may reach kFloorplanMaxBytes, an IMU
// upload upload_body_limit (--max-upload-bytes), everything else body_limit (--max-body-bytes).
template <class Head>
std::size_t route_body_limit(const Head& head, const HttpServerOptions& options) {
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

}  // namespace

HttpSession::HttpSession(net::ip::tcp::socket&& socket, std::shared_ptr<ServerState> state, std::string remote)
    // Whole headers must fit, plus one read's worth of body; the body itself goes to the parser.
    : stream_(std::move(socket), state->options.tls.get()),
      ex_(stream_.get_executor()),
      state_(std::move(state)),
      remote_(std::move(remote)),
      buffer_(state_->options.header_limit + 64 * 1024) {}

HttpSession::~HttpSession() {
  release_large_body();
  state_->connections.remove(this);
}

void HttpSession::run() {
  net::dispatch(ex_, beast::bind_front_handler(stream_.is_tls() ? &HttpSession::do_detect : &HttpSession::do_read,
                                                                  shared_from_this()));
}

void HttpSession::do_detect() {
  if (state_->stopping.load()) return do_close(false);
  // One deadline for the detection and the handshake: a client that connects and stalls (or
  // trickles a handshake) holds the connection for read_timeout at most.
  tcp().expires_after(state_->options.read_timeout);
  reading_ = true;
  beast::async_detect_ssl(tcp(), buffer_, beast::bind_front_handler(&HttpSession::on_detect, shared_from_this()));
}

void HttpSession::on_detect(beast::error_code ec, bool tls) {
  reading_ = false;
  if (ec) {
    if (ec == beast::error::timeout) state_->tls_handshake_failures.fetch_add(1);
    return do_close(false);
  }
  if (!tls) return refuse_plain();
  reading_ = true;
  stream_.tls().async_handshake(net::ssl::stream_base::server, buffer_.data(),
                                beast::bind_front_handler(&HttpSession::on_handshake, shared_from_this()));
}

void HttpSession::on_handshake(beast::error_code ec, std::size_t used) {
  reading_ = false;
  if (ec) {
    state_->tls_handshake_failures.fetch_add(1);
    log::info("tls_handshake_failed", {{"remote", remote_}, {"reason", ec == beast::error::timeout ? "timeout" : ec.message()}});
    return do_close(false);
  }
  buffer_.consume(used);
  do_read();
}

// Plain HTTP on the TLS port: one plain answer saying what to use instead, then close. Nothing
// else is served unencrypted (tokens would cross the network in clear).
void HttpSession::refuse_plain() {
  static const std::string kBody =
      R"json({"error":{"code":"tls_required","message":"this port speaks HTTPS only: use https:// (and wss:// for the stream)"}})json";
  static const std::string kAnswer = "HTTP/1.1 400 Bad Request\r\nContent-Type: application/json\r\nConnection: close\r\n"
                                     "Content-Length: " + std::to_string(kBody.size()) + "\r\n\r\n" + kBody;
  state_->tls_handshake_failures.fetch_add(1);
  log::info("tls_required", {{"remote", remote_}});
  tcp().expires_after(state_->options.read_timeout);
  net::async_write(tcp(), net::buffer(kAnswer), [self = shared_from_this()](beast::error_code ec, std::size_t) {
    self->do_close(!ec);
  });
}

void HttpSession::shutdown() {
  net::post(ex_, [self = shared_from_this()] {
    // Idle between requests: end now. Busy: on_write sees `stopping` and closes after the answer.
    if (self->reading_) self->tcp().cancel();
  });
}

void HttpSession::do_read() {
  if (state_->stopping.load()) return do_close(false);
  parser_.emplace();
  parser_->header_limit(static_cast<std::uint32_t>(state_->options.header_limit));
  // The header is read first and decides the body's limit (route_body_limit, on_header). Beast
  // checks a Content-Length against the parser's limit as the header completes, so it is the
  // largest of them here, and on_header applies the request's own.
  parser_->body_limit(std::max({state_->options.body_limit, state_->options.upload_body_limit, kFloorplanMaxBytes}));
  upload_slot_.reset();
  tcp().expires_after(state_->options.read_timeout);
  reading_ = true;
  bh::async_read_header(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::on_header, shared_from_this()));
}

void HttpSession::on_header(beast::error_code ec, std::size_t) {
  reading_ = false;
  if (ec) return on_read_error(ec);
  const auto& head = parser_->get();
  const bool floorplan = takes_floorplan(head);
  const bool upload = is_upload(head);
  body_limit_ = route_body_limit(head, state_->options);
  const auto length = parser_->content_length();
  if (length && *length > body_limit_) return on_read_error(bh::error::body_limit);
  if (floorplan && (!length || *length > state_->options.body_limit)) {
    // A floor plan over the ordinary limit: at most kMaxLargeBodies read or held at once (503).
    if (state_->large_bodies.fetch_add(1) >= ServerState::kMaxLargeBodies) {
      state_->large_bodies.fetch_sub(1);
      state_->large_bodies_refused.fetch_add(1);
      log::warn("upload_busy", {{"remote", remote_}, {"path", loggable_path(head.target())}});
      Request req = parser_->release();
      req.keep_alive(false);  // its body is still on the way: close after the answer
      return send_error(&req, 503, "busy",
                        std::to_string(ServerState::kMaxLargeBodies) + " large uploads are in progress; retry shortly",
                        {{"Retry-After", "2"}});
    }
    large_body_ = true;
  }
  if (upload) {
    // Bounds the memory of IMU uploads: each may hold upload_body_limit bytes, twice over while
    // parsed; at most max_uploads received or handled at once (429).
    if (state_->uploads.fetch_add(1) >= state_->options.max_uploads) {
      state_->uploads.fetch_sub(1);
      state_->uploads_refused.fetch_add(1);
      log::info("upload_refused", {{"remote", remote_}, {"path", loggable_path(head.target())}});
      // The body was not read, so the connection cannot carry another request: close after it.
      return send_error(nullptr, 429, "busy",
                        "another upload is being received or processed (at most " +
                            std::to_string(state_->options.max_uploads) + " at once); retry in a few seconds",
                        {{"Retry-After", "2"}});
    }
    upload_slot_ = std::shared_ptr<void>(nullptr, [state = state_](void*) { state->uploads.fetch_sub(1); });
  }
  // Chunked bodies count against this as they arrive.
  parser_->body_limit(body_limit_);
  if (parser_->is_done()) return on_read({}, 0);
  if (beast::iequals(head[bh::field::expect], "100-continue")) {
    // Any route: curl asks before it sends a body over 1 MB and, unanswered, waits a second first.
    static const std::string kContinue = "HTTP/1.1 100 Continue\r\n\r\n";
    net::async_write(stream_, net::buffer(kContinue), [self = shared_from_this()](beast::error_code wec, std::size_t) {
      if (wec) return self->do_close(false);
      self->read_body();
    });
    return;
  }
  read_body();
}

void HttpSession::read_body() {
  reading_ = true;
  bh::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
}

void HttpSession::on_read_error(beast::error_code ec) {
  if (ec == bh::error::end_of_stream) return do_close(false);
  const auto refuse = [&](unsigned status, std::string_view code, const std::string& message) {
    state_->bad_requests.fetch_add(1);
    log::info("bad_request", {{"remote", remote_}, {"status", status_text(status)}, {"reason", message}});
    send_error(nullptr, status, code, message);
  };
  // The header is parsed when its Content-Length is refused, so the route is known here.
  if (ec == bh::error::body_limit) {
    const auto& head = parser_->get();
    if (takes_floorplan(head))
      return refuse(413, "payload_too_large",
                    "floor plan image exceeds " + std::to_string(kFloorplanMaxBytes) + " bytes (20 MiB)");
    const bool upload = is_upload(head);
    return refuse(413, "payload_too_large",
                  "request body exceeds " +
                      std::to_string(upload ? state_->options.upload_body_limit : state_->options.body_limit) +
                      " bytes (" + (upload ? "--max-upload-bytes" : "--max-body-bytes") + ")");
  }
  if (ec == bh::error::header_limit || ec == beast::error_code(bh::error::buffer_overflow))
    return refuse(431, "header_too_large",
                  "request headers exceed " + std::to_string(state_->options.header_limit) + " bytes (--max-header-bytes)");
  if (ec && ec.category() == bh::make_error_code(bh::error::bad_method).category())
    return refuse(400, "bad_request", "malformed HTTP request: " + ec.message());
  if (ec == beast::error::timeout && parser_->got_some()) {
    // Beast has closed the socket already, so there is no 408 to send; the slow sender is counted.
    state_->read_timeouts.fetch_add(1);
    log::info("read_timeout", {{"remote", remote_}, {"timeout_s", std::to_string(state_->options.read_timeout.count())}});
  }
  do_close(false);  // timeout, reset, cancelled by stop(): nobody to answer
}

void HttpSession::release_large_body() {
  if (!large_body_) return;
  large_body_ = false;
  state_->large_bodies.fetch_sub(1);
}

void HttpSession::on_read(beast::error_code ec, std::size_t) {
  reading_ = false;
  if (ec) return on_read_error(ec);

  Request req = parser_->release();
  const auto admitted = state_->limiter.admit(remote_);
  if (!admitted.allowed) {
    if (admitted.first_refusal)
      log::warn("rate_limited", {{"remote", remote_}, {"path", loggable_path(req.target())},
                                 {"retry_after_s", std::to_string(admitted.retry_after.count())}});
    return send_error(&req, 429, "rate_limited",
                      "more than " + number(state_->options.rate_limit) + " requests/s (burst " +
                          number(state_->options.rate_burst) + ") from " + remote_ + "; retry after " +
                          std::to_string(admitted.retry_after.count()) + " s",
                      {{"Retry-After", std::to_string(admitted.retry_after.count())}});
  }
  handle(std::move(req));
}

void HttpSession::handle(Request&& req) {
  std::string why;
  auto target = parse_target(to_std(req.target()), &why);
  if (!target) return send_error(&req, 400, "bad_request", why);

  if (target->path == kStreamPath) {
    if (!beast::websocket::is_upgrade(req))
      return send_error(&req, 426, "upgrade_required", "/api/v1/stream is a WebSocket endpoint");
    return start_upgrade(std::move(req), std::move(*target));
  }
  if (beast::websocket::is_upgrade(req))
    return send_error(&req, 404, "not_found", "no WebSocket endpoint at this path");

  if (is_api_path(target->path)) return serve_rest(req, to_rest_request(req, std::move(*target)));
  serve_static(req, target->path);
}

void HttpSession::start_upgrade(Request&& req, RequestTarget&& target) {
  const auto origin_it = req.find(bh::field::origin);
  const std::string_view origin_value = origin_it == req.end() ? std::string_view{} : to_std(origin_it->value());
  if (!state_->origins.allows(origin_it == req.end() ? nullptr : &origin_value)) {
    state_->origin_refused.fetch_add(1);
    log::warn("origin_refused", {{"remote", remote_}, {"origin", origin_value.substr(0, 200)}});
    return send_error(&req, 403, "forbidden_origin",
                      "WebSocket connections from origin '" + std::string(origin_value.substr(0, 200)) +
                          "' are not allowed; add it with --allow-origin (see docs/http.md)");
  }
  FilterError filter_error;
  auto filter = filter_from_query(target.query, filter_error);
  HttpRequest auth_req = to_rest_request(req, std::move(target));
  auth_req.body.clear();
  auto upgrade = [self = shared_from_this(), req = std::move(req), filter = std::move(filter),
                  filter_error = std::move(filter_error)](StreamGrant grant) mutable {
    if (auto& refused = grant.refused) {
      self->state_->stream_auth_refused.fetch_add(1);
      log::warn("auth_refused", {{"remote", self->remote_}, {"method", "GET"}, {"path", kStreamPath},
                                 {"status", status_text(refused->status)}});
      return self->send_rest(req.version(), req.keep_alive(), false, std::move(*refused));
    }
    if (!filter)
      return self->send_error(&req, 400, "bad_parameter", filter_error.message + " (parameter: " + filter_error.parameter + ")");
    auto ws = std::make_shared<WebsocketSession>(std::move(self->stream_), self->state_, std::move(*filter), grant.token_id);
    self->state_->connections.add(ws, self->remote_);
    ws->run(std::move(req));
    // This session ends here; the socket belongs to the WebSocket session now.
  };
  if (!state_->authorize_stream) return upgrade(StreamGrant{});
  // The token check reads the database: a REST worker does it, the strand gets the verdict.
  auto work = [self = shared_from_this(), auth_req = std::move(auth_req), upgrade = std::move(upgrade)]() mutable {
    StreamGrant verdict;
    try {
      verdict = self->state_->authorize_stream(auth_req);
    } catch (const std::exception& e) {
      verdict.refused = HttpResponse{500, "application/json", {}, error_json("internal", std::string("token check failed: ") + e.what()), {}};
    }
    net::post(self->ex_, [upgrade = std::move(upgrade), verdict = std::move(verdict)]() mutable {
      upgrade(std::move(verdict));
    });
  };
  if (!state_->workers.try_submit(std::move(work)))
    send_error(&req, 503, "busy", "too many requests waiting for the database; retry shortly", {{"Retry-After", "1"}});
}

void HttpSession::serve_rest(const Request& req, HttpRequest&& rest_req) {
  if (!state_->rest) return send_error(&req, 404, "not_found", "no API is configured");
  const unsigned version = req.version();
  const bool keep_alive = req.keep_alive();
  const bool head = req.method() == bh::verb::head;
  // The handler may query the database for a long time: it runs on a REST worker, never on an io
  // thread, and its answer comes back to this connection's strand.
  auto work = [self = shared_from_this(), rest_req = std::move(rest_req), version, keep_alive, head,
               slot = std::move(upload_slot_)]() mutable {
    HttpResponse res;
    try {
      res = self->state_->rest(rest_req);
    } catch (const std::exception& e) {
      self->state_->handler_errors.fetch_add(1);
      res = HttpResponse{500, "application/json", {}, error_json("internal", std::string("request handler failed: ") + e.what()), {}};
    } catch (...) {
      self->state_->handler_errors.fetch_add(1);
      res = HttpResponse{500, "application/json", {}, error_json("internal", "request handler failed"), {}};
    }
    log_rest_answer(self->remote_, rest_req.method, rest_req.path, res.status);
    rest_req.body = std::string();  // the upload's memory goes back now, not with the lambda
    slot.reset();
    net::post(self->ex_, [self, version, keep_alive, head, res = std::move(res)]() mutable {
      self->send_rest(version, keep_alive, head, std::move(res));
    });
  };
  if (!state_->workers.try_submit(std::move(work))) {
    log::warn("rest_queue_full", {{"remote", remote_}, {"path", loggable_path(req.target())}});
    send_error(&req, 503, "busy",
               "more than " + std::to_string(state_->options.rest_queue_limit) +
                   " requests are waiting for the database; retry after 1 s",
               {{"Retry-After", "1"}});
  }
}

void HttpSession::send_rest(unsigned version, bool keep_alive, bool head, HttpResponse&& res) {
  if (res.next_chunk) return start_stream(version, keep_alive, head, std::move(res));
  bh::response<bh::string_body> out{static_cast<bh::status>(res.status), version};
  apply_rest_head(out.base(), res);
  out.keep_alive(keep_alive);
  out.body() = std::move(res.body);
  out.prepare_payload();
  if (head) out.body().clear();  // Content-Length stays that of the GET answer
  send(std::move(out));
}

void HttpSession::serve_static(const Request& req, const std::string& path) {
  if (req.method() != bh::verb::get && req.method() != bh::verb::head) {
    send_error(&req, 405, "method_not_allowed", "static files accept GET and HEAD only");
    return;
  }
  const auto found = state_->files.resolve(path);
  if (found.status == StaticFiles::Status::bad_path) return send_error(&req, 400, "bad_path", found.reason);
  if (found.status == StaticFiles::Status::not_found) return send_error(&req, 404, "not_found", "no such file");

  beast::error_code ec;
  bh::file_body::value_type body;
  body.open(found.file.c_str(), beast::file_mode::scan, ec);
  if (ec) return send_error(&req, 404, "not_found", "no such file");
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
    return send(std::move(res));
  }
  if (req.method() == bh::verb::head) {
    bh::response<bh::empty_body> res{bh::status::ok, req.version()};
    set_head(res);
    res.content_length(size);
    return send(std::move(res));
  }
  bh::response<bh::file_body> res{std::piecewise_construct, std::make_tuple(std::move(body)),
                                   std::make_tuple(bh::status::ok, req.version())};
  set_head(res);
  res.content_length(size);
  send(std::move(res));
}

void HttpSession::send_error(const Request* req, unsigned status, std::string_view code, std::string_view message,
                             const ExtraHeaders& extra) {
  bh::response<bh::string_body> res{static_cast<bh::status>(status), req ? req->version() : 11};
  res.set(bh::field::content_type, "application/json");
  res.set(bh::field::cache_control, "no-store");
  if (status == 405) res.set(bh::field::allow, "GET, HEAD");
  for (const auto& [name, value] : extra) res.set(name, value);
  add_security_headers(res.base());
  // Without a parsed request the rest of the stream cannot be trusted: answer, then close.
  res.keep_alive(req ? req->keep_alive() : false);
  res.body() = error_json(code, message);
  res.prepare_payload();
  if (req && req->method() == bh::verb::head) res.body().clear();
  send(std::move(res));
}

template <class Body>
void HttpSession::send(bh::response<Body>&& res) {
  auto sp = std::make_shared<bh::response<Body>>(std::move(res));
  tcp().expires_after(state_->options.read_timeout);
  bh::async_write(stream_, *sp, [self = shared_from_this(), sp](beast::error_code ec, std::size_t n) {
    self->on_write(sp->need_eof(), ec, n);
  });
}

void HttpSession::on_write(bool close, beast::error_code ec, std::size_t) {
  release_large_body();  // the answer is out: the request and its body are gone
  if (ec) return do_close(false);
  if (close) return do_close(true);
  do_read();
}

void HttpSession::start_stream(unsigned version, bool keep_alive, bool head, HttpResponse&& res) {
  streaming_ = std::make_unique<Streaming>();
  auto& s = *streaming_;
  s.head.result(static_cast<bh::status>(res.status));
  s.head.version(version);
  apply_rest_head(s.head.base(), res);
  s.head.keep_alive(keep_alive);
  s.head.chunked(true);
  s.next_chunk = std::move(res.next_chunk);
  s.pending = std::move(res.body);
  s.head_only = head;
  tcp().expires_after(state_->options.read_timeout);
  bh::async_write_header(stream_, s.serializer, beast::bind_front_handler(&HttpSession::on_stream_header, shared_from_this()));
}

void HttpSession::on_stream_header(beast::error_code ec, std::size_t) {
  if (ec) return do_close(false);
  if (streaming_->head_only) {
    const bool close = streaming_->head.need_eof();
    streaming_.reset();
    return on_write(close, {}, 0);
  }
  write_next_chunk();
}

void HttpSession::write_next_chunk() {
  if (streaming_->done || streaming_->pending.size() >= kChunkTarget) return send_gathered(false);
  // next_chunk reads the database: a worker calls it. Only one gather per connection is ever
  // outstanding and the strand does not touch streaming_ meanwhile.
  state_->workers.submit_continuation([self = shared_from_this()] { self->gather_chunk(); });
}

void HttpSession::gather_chunk() {
  auto& s = *streaming_;
  bool failed = false;
  for (int calls = 0; !s.done && s.pending.size() < kChunkTarget && calls < kCallsPerChunk; ++calls) {
    s.piece.clear();
    bool more = false;
    try {
      more = s.next_chunk(s.piece);
    } catch (const std::exception& e) {
      log::error("stream_failed", {{"remote", remote_}, {"reason", e.what()}});
      failed = true;
      break;
    } catch (...) {
      failed = true;
      break;
    }
    s.pending += s.piece;
    if (!more) s.done = true;
  }
  net::post(ex_, [self = shared_from_this(), failed] { self->send_gathered(failed); });
}

void HttpSession::send_gathered(bool failed) {
  if (failed) {
    // Headers are gone already; ending without the last chunk tells the client it is cut short.
    state_->handler_errors.fetch_add(1);
    streaming_.reset();
    return do_close(false);
  }
  auto& s = *streaming_;
  tcp().expires_after(state_->options.read_timeout);
  if (!s.pending.empty()) {
    s.writing.swap(s.pending);
    s.pending.clear();
    net::async_write(stream_, bh::make_chunk(net::buffer(s.writing)),
                     beast::bind_front_handler(&HttpSession::on_chunk_written, shared_from_this()));
    return;
  }
  if (!s.done) {
    // Only empty pieces so far: yield the strand, then ask again.
    net::post(ex_, beast::bind_front_handler(&HttpSession::write_next_chunk, shared_from_this()));
    return;
  }
  net::async_write(stream_, bh::make_chunk_last(), [self = shared_from_this()](beast::error_code ec2, std::size_t n) {
    const bool close = self->streaming_->head.need_eof();
    self->streaming_.reset();
    self->on_write(close, ec2, n);
  });
}

void HttpSession::on_chunk_written(beast::error_code ec, std::size_t) {
  if (ec) {
    streaming_.reset();
    return do_close(false);
  }
  write_next_chunk();
}

void HttpSession::do_close(bool linger) {
  if (closed_) return;
  beast::error_code ec;
  tcp().socket().shutdown(net::ip::tcp::socket::shutdown_send, ec);
  if (!linger || state_->stopping.load() || ec) {
    closed_ = true;
    tcp().socket().close(ec);
    return;
  }
  drain_budget_ = kDrainLimit;
  tcp().expires_after(kDrainTimeout);
  do_drain();
}

// Reads the TCP layer: TLS records are discarded unread like plain bytes.
void HttpSession::do_drain() {
  tcp().async_read_some(net::buffer(drain_buffer_), [self = shared_from_this()](beast::error_code ec, std::size_t n) {
    if (ec || n >= self->drain_budget_) {
      self->closed_ = true;
      beast::error_code ignored;
      self->tcp().socket().close(ignored);
      return;
    }
    self->drain_budget_ -= n;
    self->do_drain();
  });
}

}  // namespace uwbfuse::server::http
