#pragma once
// Ends the streams of revoked tokens. A WebSocket is authorised once, at its upgrade, so a token
// revoked afterwards (`uwbfuse token revoke`, in another process) would otherwise keep its
// streams open for as long as they last. Every `stream_token_recheck`, while some stream runs on
// a token, a REST worker reads the tokens still allowed (a database read, never on an io thread)
// and the hub closes the others with 1008 "token revoked".
#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <atomic>
#include <memory>

namespace uwbfuse::server::http {

struct ServerState;

class StreamTokenRecheck : public std::enable_shared_from_this<StreamTokenRecheck> {
 public:
  StreamTokenRecheck(boost::asio::io_context& ioc, std::shared_ptr<ServerState> state);
  void run();
  void stop();  // any thread

 private:
  void arm();
  void check();

  boost::asio::strand<boost::asio::io_context::executor_type> strand_;
  boost::asio::steady_timer timer_;  // strand-only
  const std::shared_ptr<ServerState> state_;
  std::atomic<bool> in_flight_{false};  // one database read at a time, however slow it is
  bool stopped_ = false;                // strand-only
};

}  // namespace uwbfuse::server::http
