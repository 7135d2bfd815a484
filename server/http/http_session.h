#pragma once
// One HTTP connection (advanced_server's http_session): the I/O only. A strand, a timeout on every
// read and write, one request at a time. With TLS (server-flex's ssl session): first a check that
// the client speaks TLS at all, then the handshake, both within read_timeout. What to answer is
// decided by http_decisions.h (limits, rate limit, routing, the upgrade's checks, static files);
// a streamed REST body's state machine is a ChunkedWriter (chunked_writer.h).
//
// Threads: every member is touched on the strand (ex_) only, except while a REST worker runs a
// task this session submitted: the worker then owns the request it was given, or the
// ChunkedWriter during a gather, and the strand does not touch them until the worker posts back.
#include <array>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/http/message.hpp>
#include <boost/beast/http/parser.hpp>
#include <boost/beast/http/string_body.hpp>
#include <memory>
#include <optional>
#include <string>

#include "server/http/chunked_writer.h"
#include "server/http/connection_tracker.h"
#include "server/http/http_decisions.h"
#include "server/http/rest_types.h"
#include "server/http/session_stream.h"

namespace uwbfuse::server::http {

struct ServerState;

class HttpSession : public Connection, public std::enable_shared_from_this<HttpSession> {
 public:
  // remote: the peer's address as the listener read it ("unknown" if it could not).
  HttpSession(boost::asio::ip::tcp::socket&& socket, std::shared_ptr<ServerState> state, std::string remote);
  ~HttpSession() override;

  void run();
  void shutdown() override;

 private:
  void do_detect();  // TLS: does the client speak TLS? (a plain request gets a plain 400)
  void on_detect(boost::beast::error_code ec, bool tls);
  void on_handshake(boost::beast::error_code ec, std::size_t used);
  void refuse_plain();  // plain HTTP on the TLS port
  void do_read();
  void on_header(boost::beast::error_code ec, std::size_t bytes);
  void read_body();
  void on_read(boost::beast::error_code ec, std::size_t bytes);
  void on_read_error(boost::beast::error_code ec);
  void start_upgrade(Request&& req, StreamUpgrade&& upgrade);
  void upgrade(Request&& req, StreamUpgrade&& upgrade, StreamGrant&& grant);
  void serve_rest(const Request& req, HttpRequest&& rest_req);
  // On the strand, with the handler's answer (computed on a REST worker).
  void send_rest(unsigned version, bool keep_alive, bool head, HttpResponse&& res);
  void send_reply(Reply&& reply);
  template <class Body>
  void send(boost::beast::http::response<Body>&& res);
  void on_write(bool close, boost::beast::error_code ec, std::size_t bytes);

  // Streamed (chunked) REST bodies: does what chunks_->next() says.
  void start_stream(unsigned version, bool keep_alive, bool head, HttpResponse&& res);
  void on_stream_header(boost::beast::error_code ec, std::size_t bytes);
  void step_stream();
  void on_chunk_written(boost::beast::error_code ec, std::size_t bytes);

  // Closing: after an error answer the client may still be sending; reading (and discarding)
  // until it closes, within a bound, keeps the kernel from resetting the connection before the
  // client has read the answer.
  void do_close(bool linger);
  void do_drain();

  boost::beast::tcp_stream& tcp() { return stream_.next_layer(); }  // timeouts and the socket

  SessionStream stream_;
  const SessionStream::executor_type ex_;  // the strand; stays when stream_ moves to a WebsocketSession
  const std::shared_ptr<ServerState> state_;  // shared by every session; guards its own fields
  const std::string remote_;  // the client's address, for the rate limit and the logs
  boost::beast::flat_buffer buffer_;
  std::optional<RequestParser> parser_;
  bool reading_ = false;  // a read is in flight (shutdown() cancels it)
  // Held while an upload body is received and handled (ServerState::uploads): moved into the REST
  // task with the request, released by it.
  std::shared_ptr<void> upload_slot_;
  // Held while a large body (a floor plan) is received and answered (ServerState::large_bodies).
  std::shared_ptr<void> large_body_slot_;
  bool closed_ = false;
  std::unique_ptr<ChunkedWriter> chunks_;  // while a streamed body is written

  std::array<char, 4096> drain_buffer_{};
  std::size_t drain_budget_ = 0;
};

}  // namespace uwbfuse::server::http
