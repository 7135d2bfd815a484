#include "server/http/http_session.h"

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core/bind_handler.hpp>
#include <boost/beast/core/detect_ssl.hpp>
#include <boost/beast/core/string.hpp>
#include <boost/beast/http/chunk_encode.hpp>
#include <boost/beast/http/read.hpp>
#include <boost/beast/http/write.hpp>

#include "server/http/beast_string.h"
#include "server/http/server_state.h"
#include "server/http/websocket_session.h"
#include "server/log/logger.h"

namespace uwbfuse::server::http {
namespace beast = boost::beast;
namespace bh = beast::http;
namespace net = boost::asio;

namespace {
constexpr std::size_t kDrainLimit = 1 << 20;
constexpr std::chrono::seconds kDrainTimeout{1};
}  // namespace

HttpSession::HttpSession(net::ip::tcp::socket&& socket, std::shared_ptr<ServerState> state, std::string remote)
    // Whole headers must fit, plus one read's worth of body; the body itself goes to the parser.
    : stream_(std::move(socket), state->options.tls.get()),
      ex_(stream_.get_executor()),
      state_(std::move(state)),
      remote_(std::move(remote)),
      buffer_(state_->options.header_limit + 64 * 1024) {}

HttpSession::~HttpSession() {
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

void HttpSession::refuse_plain() {
  const std::string_view answer = plain_on_tls_reply(*state_, remote_);  // static storage
  tcp().expires_after(state_->options.read_timeout);
  net::async_write(tcp(), net::buffer(answer.data(), answer.size()), [self = shared_from_this()](beast::error_code ec, std::size_t) {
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
  // The header is read first and decides the body's limit (admit_header, on_header). Beast checks
  // a Content-Length against the parser's limit as the header completes, so it is the largest of
  // them here, and on_header applies the request's own.
  parser_->body_limit(max_body_limit(*state_));
  upload_slot_.reset();
  tcp().expires_after(state_->options.read_timeout);
  reading_ = true;
  bh::async_read_header(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::on_header, shared_from_this()));
}

void HttpSession::on_header(beast::error_code ec, std::size_t) {
  reading_ = false;
  if (ec) return on_read_error(ec);
  const auto length = parser_->content_length();  // a boost::optional
  auto verdict = admit_header(parser_->get(), length ? std::optional<std::uint64_t>(*length) : std::nullopt, *state_, remote_);
  if (verdict.refused) return send(std::move(*verdict.refused));
  large_body_slot_ = std::move(verdict.large_body);
  upload_slot_ = std::move(verdict.upload);
  // Chunked bodies count against this as they arrive.
  parser_->body_limit(verdict.body_limit);
  if (parser_->is_done()) return on_read({}, 0);
  if (beast::iequals(parser_->get()[bh::field::expect], "100-continue")) {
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
  if (auto answer = read_error_reply(ec, *parser_, *state_, remote_)) return send(std::move(*answer));
  do_close(false);
}

void HttpSession::on_read(beast::error_code ec, std::size_t) {
  reading_ = false;
  if (ec) return on_read_error(ec);

  Request req = parser_->release();
  if (auto refused = rate_limit_reply(req, *state_, remote_)) return send(std::move(*refused));
  auto next = route(req, *state_, remote_);
  if (auto* rest = std::get_if<ServeRest>(&next)) return serve_rest(req, std::move(rest->request));
  if (auto* up = std::get_if<StreamUpgrade>(&next)) return start_upgrade(std::move(req), std::move(*up));
  send_reply(std::move(std::get<Reply>(next)));
}

void HttpSession::start_upgrade(Request&& req, StreamUpgrade&& up) {
  if (!state_->authorize_stream) return upgrade(std::move(req), std::move(up), StreamGrant{});
  // The token check reads the database: a REST worker does it, the strand gets the verdict.
  const unsigned version = req.version();
  const bool keep_alive = req.keep_alive();
  auto work = [self = shared_from_this(), req = std::move(req), up = std::move(up)]() mutable {
    StreamGrant verdict = call_authorizer(*self->state_, up.auth);
    net::post(self->ex_, [self, req = std::move(req), up = std::move(up), verdict = std::move(verdict)]() mutable {
      self->upgrade(std::move(req), std::move(up), std::move(verdict));
    });
  };
  if (!state_->workers.try_submit(std::move(work))) {
    // The task, and the request with it, was not taken: answer from what was kept.
    Request answered{bh::verb::get, to_beast(kStreamPath), version};
    answered.keep_alive(keep_alive);
    send(upgrade_busy_reply(answered));
  }
}

void HttpSession::upgrade(Request&& req, StreamUpgrade&& up, StreamGrant&& grant) {
  if (auto refused = upgrade_refusal(req, grant, up, *state_, remote_)) return send(std::move(*refused));
  auto ws = std::make_shared<WebsocketSession>(std::move(stream_), state_, std::move(*up.filter), grant.token_id);
  state_->connections.add(ws, remote_);
  ws->run(std::move(req));
  // This session ends here; the socket belongs to the WebSocket session now.
}

void HttpSession::serve_rest(const Request& req, HttpRequest&& rest_req) {
  const unsigned version = req.version();
  const bool keep_alive = req.keep_alive();
  const bool head = req.method() == bh::verb::head;
  // The handler may query the database for a long time: it runs on a REST worker, never on an io
  // thread, and its answer comes back to this connection's strand.
  auto work = [self = shared_from_this(), rest_req = std::move(rest_req), version, keep_alive, head,
               slot = std::move(upload_slot_)]() mutable {
    HttpResponse res = call_handler(*self->state_, rest_req, self->remote_);
    rest_req.body = std::string();  // the upload's memory goes back now, not with the lambda
    slot.reset();
    net::post(self->ex_, [self, version, keep_alive, head, res = std::move(res)]() mutable {
      self->send_rest(version, keep_alive, head, std::move(res));
    });
  };
  if (!state_->workers.try_submit(std::move(work))) send(rest_busy_reply(req, *state_, remote_));
}

void HttpSession::send_rest(unsigned version, bool keep_alive, bool head, HttpResponse&& res) {
  if (res.next_chunk) return start_stream(version, keep_alive, head, std::move(res));
  send(rest_reply(version, keep_alive, head, std::move(res)));
}

void HttpSession::send_reply(Reply&& reply) {
  std::visit([this](auto& res) { send(std::move(res)); }, reply);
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
  large_body_slot_.reset();  // the answer is out: the request and its body are gone
  if (ec) return do_close(false);
  if (close) return do_close(true);
  do_read();
}

void HttpSession::start_stream(unsigned version, bool keep_alive, bool head, HttpResponse&& res) {
  chunks_ = std::make_unique<ChunkedWriter>(std::move(res), version, keep_alive, head);
  tcp().expires_after(state_->options.read_timeout);
  bh::async_write_header(stream_, chunks_->header_serializer(),
                         beast::bind_front_handler(&HttpSession::on_stream_header, shared_from_this()));
}

void HttpSession::on_stream_header(beast::error_code ec, std::size_t) {
  if (ec) {
    chunks_.reset();
    return do_close(false);
  }
  if (chunks_->head_only()) {
    const bool close = chunks_->close_after();
    chunks_.reset();
    return on_write(close, {}, 0);
  }
  step_stream();
}

void HttpSession::step_stream() {
  switch (chunks_->next()) {
    case ChunkedWriter::Next::gather:
      // next_chunk reads the database: a worker calls it. Only one gather per connection is ever
      // outstanding and the strand does not touch chunks_ meanwhile.
      state_->workers.submit_continuation([self = shared_from_this()] {
        self->chunks_->gather();
        net::post(self->ex_, beast::bind_front_handler(&HttpSession::step_stream, self));
      });
      return;
    case ChunkedWriter::Next::write: {
      tcp().expires_after(state_->options.read_timeout);
      const std::string_view chunk = chunks_->take_chunk();
      net::async_write(stream_, bh::make_chunk(net::buffer(chunk.data(), chunk.size())),
                       beast::bind_front_handler(&HttpSession::on_chunk_written, shared_from_this()));
      return;
    }
    case ChunkedWriter::Next::yield:
      net::post(ex_, beast::bind_front_handler(&HttpSession::step_stream, shared_from_this()));
      return;
    case ChunkedWriter::Next::write_last:
      tcp().expires_after(state_->options.read_timeout);
      net::async_write(stream_, bh::make_chunk_last(), [self = shared_from_this()](beast::error_code ec, std::size_t n) {
        const bool close = self->chunks_->close_after();
        self->chunks_.reset();
        self->on_write(close, ec, n);
      });
      return;
    case ChunkedWriter::Next::failed:
      // Headers are gone already; ending without the last chunk tells the client it is cut short.
      log::error("stream_failed", {{"remote", remote_}, {"reason", chunks_->error()}});
      state_->handler_errors.fetch_add(1);
      chunks_.reset();
      return do_close(false);
  }
}

void HttpSession::on_chunk_written(beast::error_code ec, std::size_t) {
  if (ec) {
    chunks_.reset();
    return do_close(false);
  }
  step_stream();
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
