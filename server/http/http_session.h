#pragma once
// One HTTP connection (advanced_server's http_session): a strand, a timeout on every read and
// write, body and header limits, one request at a time. With TLS (server-flex's ssl session):
// first a check that the client speaks TLS at all, then the handshake, both within read_timeout. Routes to the WebSocket stream, the REST
// handler (buffered or chunked streamed responses) or the static files.
#include <array>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/http/empty_body.hpp>
#include <boost/beast/http/message.hpp>
#include <boost/beast/http/parser.hpp>
#include <boost/beast/http/serializer.hpp>
#include <boost/beast/http/string_body.hpp>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "server/http/connection_tracker.h"
#include "server/http/request_target.h"
#include "server/http/rest_types.h"
#include "server/http/session_stream.h"

namespace uwbfuse::server::http {

struct ServerState;

class HttpSession : public Connection, public std::enable_shared_from_this<HttpSession> {
 public:
  using Request = boost::beast::http::request<boost::beast::http::string_body>;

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
  // The read failed (too large, malformed, timed out): answer what can be answered, or close.
  void on_read_error(boost::beast::error_code ec);
  void release_large_body();
  void handle(Request&& req);
  // WebSocket upgrade of /api/v1/stream: Origin, subscription and token checks, then the handover.
  void start_upgrade(Request&& req, RequestTarget&& target);
  void serve_rest(const Request& req, HttpRequest&& rest_req);
  // On the strand, with the handler's answer (computed on a REST worker).
  void send_rest(unsigned version, bool keep_alive, bool head, HttpResponse&& res);
  void serve_static(const Request& req, const std::string& path);
  using ExtraHeaders = std::vector<std::pair<std::string, std::string>>;
  void send_error(const Request* req, unsigned status, std::string_view code, std::string_view message,
                  const ExtraHeaders& extra = {});
  template <class Body>
  void send(boost::beast::http::response<Body>&& res);
  void on_write(bool close, boost::beast::error_code ec, std::size_t bytes);

  // Streamed (chunked) REST bodies.
  void start_stream(unsigned version, bool keep_alive, bool head, HttpResponse&& res);
  void on_stream_header(boost::beast::error_code ec, std::size_t bytes);
  void write_next_chunk();   // hands the gathering of the next chunk to a REST worker
  void gather_chunk();       // on the worker: calls next_chunk until about a chunk is pending
  void send_gathered(bool failed);  // back on the strand
  void on_chunk_written(boost::beast::error_code ec, std::size_t bytes);

  // Closing: after an error answer the client may still be sending; reading (and discarding)
  // until it closes, within a bound, keeps the kernel from resetting the connection before the
  // client has read the answer.
  void do_close(bool linger);
  void do_drain();

  boost::beast::tcp_stream& tcp() { return stream_.next_layer(); }  // timeouts and the socket

  SessionStream stream_;
  const SessionStream::executor_type ex_;  // the strand; stays when stream_ moves to a WebsocketSession
  std::shared_ptr<ServerState> state_;
  std::string remote_;  // the client's address, for the rate limit and the logs
  boost::beast::flat_buffer buffer_;
  std::optional<boost::beast::http::request_parser<boost::beast::http::string_body>> parser_;
  bool reading_ = false;
  // Held while an upload body is received and handled (ServerState::uploads); released with it.
  std::shared_ptr<void> upload_slot_;
  bool large_body_ = false;  // holds one of ServerState::large_bodies
  std::size_t body_limit_ = 0;  // of the request being read, bytes
  bool closed_ = false;

  struct Streaming {
    boost::beast::http::response<boost::beast::http::empty_body> head;
    boost::beast::http::response_serializer<boost::beast::http::empty_body> serializer{head};
    std::function<bool(std::string&)> next_chunk;
    std::string pending;  // bytes gathered for the next chunk
    std::string piece;    // what one next_chunk call appends
    std::string writing;  // the chunk on the wire
    bool done = false;
    bool head_only = false;
  };
  std::unique_ptr<Streaming> streaming_;

  std::array<char, 4096> drain_buffer_{};
  std::size_t drain_budget_ = 0;
};

}  // namespace uwbfuse::server::http
