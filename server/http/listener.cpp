#include "server/http/listener.h"

#include <boost/asio/dispatch.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core/bind_handler.hpp>

#include "server/http/http_session.h"
#include "server/http/server_state.h"
#include "server/log/logger.h"

namespace uwbfuse::server::http {
namespace net = boost::asio;

namespace {

// Over a connection limit: a short 503 written straight into the fresh socket's empty kernel
// buffer (non-blocking, so it never waits for the client), then the socket is closed. The client
// learns why instead of seeing a bare reset, and no session or buffer is spent on it.
std::string refusal(const std::string& message) {
  const std::string body = R"({"error":{"code":"too_many_connections","message":")" + message + R"("}})";
  return "HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/json\r\nRetry-After: 1\r\nConnection: "
         "close\r\nContent-Length: " +
         std::to_string(body.size()) + "\r\n\r\n" + body;
}

void refuse_connection(net::ip::tcp::socket& socket, const std::string& answer) {
  boost::system::error_code ec;
  socket.non_blocking(true, ec);
  socket.write_some(net::buffer(answer), ec);
  socket.shutdown(net::ip::tcp::socket::shutdown_send, ec);
  socket.close(ec);
}

}  // namespace

Listener::Listener(net::io_context& ioc, net::ip::tcp::acceptor&& acceptor, std::shared_ptr<ServerState> state)
    : ioc_(ioc), acceptor_(std::move(acceptor)), retry_(acceptor_.get_executor()), state_(std::move(state)) {}

void Listener::run() {
  net::dispatch(acceptor_.get_executor(), boost::beast::bind_front_handler(&Listener::do_accept, shared_from_this()));
}

void Listener::stop() {
  net::dispatch(acceptor_.get_executor(), [self = shared_from_this()] {
    boost::system::error_code ec;
    self->acceptor_.close(ec);
    self->retry_.cancel();
  });
}

void Listener::do_accept() {
  if (!acceptor_.is_open()) return;
  // Each connection gets its own strand: its handlers never run concurrently with each other.
  acceptor_.async_accept(net::make_strand(ioc_), boost::beast::bind_front_handler(&Listener::on_accept, shared_from_this()));
}

void Listener::on_accept(boost::system::error_code ec, net::ip::tcp::socket socket) {
  if (ec == net::error::operation_aborted || state_->stopping.load()) return;
  if (ec) {
    // Out of descriptors and the like: retrying at once would spin, so wait a little.
    retry_.expires_after(std::chrono::milliseconds(100));
    retry_.async_wait([self = shared_from_this()](boost::system::error_code wait_ec) {
      if (!wait_ec) self->do_accept();
    });
    return;
  }
  // Read once: the per-address cap, the refusal's log line and the session's own logs use it.
  boost::system::error_code ep_ec;
  const auto ep = socket.remote_endpoint(ep_ec);
  std::string address = ep_ec ? std::string("unknown") : ep.address().to_string();
  if (state_->connections.size() >= state_->options.max_connections) {
    refuse(socket, false, address);
  } else if (state_->connections.count_from(address) >= state_->options.max_connections_per_address) {
    refuse(socket, true, address);
  } else {
    // Accepts run one at a time on the acceptor, so the count above still holds here (upgrades
    // add connections without the check, never new addresses).
    auto session = std::make_shared<HttpSession>(std::move(socket), state_, address);
    if (state_->connections.try_add(session, address))
      session->run();
    else  // another thread filled the last place meanwhile (upgrades); its destructor closes the socket
      state_->rejected_connections.fetch_add(1);
  }
  do_accept();
}

void Listener::refuse(net::ip::tcp::socket& socket, bool per_address, const std::string& address) {
  const auto n = state_->rejected_connections.fetch_add(1) + 1;
  if (per_address) state_->rejected_connections_per_address.fetch_add(1);
  const std::size_t limit =
      per_address ? state_->options.max_connections_per_address : state_->options.max_connections;
  // At most one line a second, however fast connections are refused.
  const auto now = std::chrono::steady_clock::now();
  if (now - last_refusal_log_ >= std::chrono::seconds(1)) {
    last_refusal_log_ = now;
    log::warn("connection_refused", {{"reason", per_address ? "max_connections_per_address" : "max_connections"},
                                     {"limit", std::to_string(limit)},
                                     {"remote", address},
                                     {"refused_total", std::to_string(n)}});
  }
  static const std::string kFull = refusal("the server has its maximum of open connections; retry later");
  const std::string answer =
      per_address ? refusal("this address has its maximum of " + std::to_string(limit) +
                            " open connections (--max-connections-per-address); close some, or retry later")
                  : kFull;
  refuse_connection(socket, answer);
}

}  // namespace uwbfuse::server::http
