#pragma once
// Accepts connections and gives each its own strand and HttpSession.
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <memory>
#include <string>

namespace uwbfuse::server::http {

struct ServerState;

class Listener : public std::enable_shared_from_this<Listener> {
 public:
  // `acceptor` is open, bound and listening, on a strand of `ioc`.
  Listener(boost::asio::io_context& ioc, boost::asio::ip::tcp::acceptor&& acceptor, std::shared_ptr<ServerState> state);

  void run();
  void stop();  // any thread: close the acceptor on its strand

 private:
  void do_accept();
  void on_accept(boost::system::error_code ec, boost::asio::ip::tcp::socket socket);
  // Over max_connections (or, per_address, max_connections_per_address): 503, close, count, log.
  void refuse(boost::asio::ip::tcp::socket& socket, bool per_address, const std::string& address);

  // On the acceptor's strand only (acceptor_.get_executor(): start(), stop() and the accept
  // handlers are dispatched there).
  boost::asio::io_context& ioc_;
  boost::asio::ip::tcp::acceptor acceptor_;
  boost::asio::steady_timer retry_;  // backs off after an accept error (e.g. out of descriptors)
  std::shared_ptr<ServerState> state_;
  std::chrono::steady_clock::time_point last_refusal_log_{};
};

}  // namespace uwbfuse::server::http
