// The hub holds its WebSocket sessions by weak reference: a session that is destroyed without
// leave() (an error path that forgot it) is no longer counted, sent to, or kept alive. Real
// sessions over unconnected sockets, joined to the hub directly: no network is needed to see it.
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <catch2/catch.hpp>
#include <memory>

#include "server/http/server_state.h"
#include "server/http/websocket_hub.h"
#include "server/http/websocket_session.h"

using namespace uwbfuse::server;
using namespace uwbfuse::server::http;
namespace net = boost::asio;

namespace {

std::shared_ptr<WebsocketSession> make_session(net::io_context& ioc, const std::shared_ptr<ServerState>& state,
                                               std::int64_t token_id = 0) {
  return std::make_shared<WebsocketSession>(SessionStream(net::ip::tcp::socket(ioc), nullptr), state, StreamFilter{},
                                            token_id);
}

Message msg(const char* text) { return std::make_shared<const std::string>(text); }

}  // namespace

TEST_CASE("a session destroyed without leave is neither counted nor sent to", "[http][hub]") {
  net::io_context ioc;  // never run: a scheduled write stays queued, which the counters show
  auto state = std::make_shared<ServerState>(HttpServerOptions{}, RestHandler{});
  auto& hub = *state->hub;
  auto kept = make_session(ioc, state);
  auto lost = make_session(ioc, state, 7);
  hub.join(kept);
  hub.join(lost);
  CHECK(hub.counters().clients == 2);
  CHECK(hub.any_token_streams());

  std::weak_ptr<WebsocketSession> watch = lost;
  lost.reset();  // its last owner: the hub must not have been one
  CHECK(watch.expired());
  CHECK(hub.counters().clients == 1);
  CHECK_FALSE(hub.any_token_streams());

  hub.publish("T0", "fused", msg("{}"));
  const auto c = hub.counters();
  CHECK(c.published == 1);
  CHECK(c.write_wakeups == 1);  // the kept session's write, and no other
  CHECK(c.clients == 1);
  CHECK(hub.close_revoked({}) == 0);  // the token stream is gone, nothing to close
}

TEST_CASE("a session that left is not sent to, one that joins later gets the snapshot", "[http][hub]") {
  net::io_context ioc;
  auto state = std::make_shared<ServerState>(HttpServerOptions{}, RestHandler{});
  auto& hub = *state->hub;
  auto first = make_session(ioc, state);
  hub.join(first);
  hub.leave(first.get());
  CHECK(hub.counters().clients == 0);
  hub.publish("T0", "uwb", msg("{}"));
  CHECK(hub.counters().write_wakeups == 0);

  auto second = make_session(ioc, state);
  hub.join(second);  // the snapshot holds T0/uwb
  CHECK(hub.counters().clients == 1);
  CHECK(hub.counters().write_wakeups == 1);
}
