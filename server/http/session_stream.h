#pragma once
// The byte stream under one connection: plain TCP, or TLS over TCP when the server has a
// certificate (docs/http.md, "TLS"). One type for both, so HttpSession and WebsocketSession are
// written once: reads and writes go to whichever layer is there, the timeouts always sit on the
// TCP layer below (beast::get_lowest_layer), and the WebSocket teardown is forwarded.
#include <boost/asio/ssl/context.hpp>
#include <boost/beast/core/tcp_stream.hpp>
#include <boost/beast/ssl/ssl_stream.hpp>
#include <boost/beast/websocket/teardown.hpp>
#include <optional>
#include <utility>

namespace uwbfuse::server::http {

class SessionStream {
 public:
  using executor_type = boost::beast::tcp_stream::executor_type;
  using Tls = boost::beast::ssl_stream<boost::beast::tcp_stream>;

  // `tls` null: plain TCP.
  SessionStream(boost::asio::ip::tcp::socket&& socket, boost::asio::ssl::context* tls) {
    if (tls) tls_.emplace(std::move(socket), *tls);
    else plain_.emplace(std::move(socket));
  }

  bool is_tls() const { return tls_.has_value(); }
  Tls& tls() { return *tls_; }
  // The TCP layer (timeouts, the socket); Beast's get_lowest_layer finds it through this.
  boost::beast::tcp_stream& next_layer() { return tls_ ? tls_->next_layer() : *plain_; }
  const boost::beast::tcp_stream& next_layer() const { return tls_ ? tls_->next_layer() : *plain_; }
  executor_type get_executor() { return next_layer().get_executor(); }

  template <class MutableBuffers, class Handler>
  void async_read_some(const MutableBuffers& buffers, Handler&& handler) {
    if (tls_) tls_->async_read_some(buffers, std::forward<Handler>(handler));
    else plain_->async_read_some(buffers, std::forward<Handler>(handler));
  }
  template <class ConstBuffers, class Handler>
  void async_write_some(const ConstBuffers& buffers, Handler&& handler) {
    if (tls_) tls_->async_write_some(buffers, std::forward<Handler>(handler));
    else plain_->async_write_some(buffers, std::forward<Handler>(handler));
  }

  // The WebSocket close: TLS close_notify and then TCP, or TCP alone.
  friend void teardown(boost::beast::role_type role, SessionStream& s, boost::beast::error_code& ec) {
    using boost::beast::websocket::teardown;
    if (s.tls_) teardown(role, *s.tls_, ec);
    else teardown(role, s.plain_->socket(), ec);
  }
  template <class Handler>
  friend void async_teardown(boost::beast::role_type role, SessionStream& s, Handler&& handler) {
    using boost::beast::websocket::async_teardown;
    if (s.tls_) async_teardown(role, *s.tls_, std::forward<Handler>(handler));
    else async_teardown(role, s.plain_->socket(), std::forward<Handler>(handler));
  }

 private:
  std::optional<boost::beast::tcp_stream> plain_;
  std::optional<Tls> tls_;
};

}  // namespace uwbfuse::server::http
