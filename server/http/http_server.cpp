#include "server/http/http_server.h"

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/strand.hpp>
#include <stdexcept>

#include "server/http/listener.h"
#include "server/http/server_state.h"
#include "server/http/stream_token_recheck.h"
#include "server/os/thread_role.h"

namespace uwbfuse::server::http {
namespace net = boost::asio;
using tcp = net::ip::tcp;

namespace {

std::string host_port(const std::string& host, std::uint16_t port) { return host + ":" + std::to_string(port); }

tcp::endpoint resolve_endpoint(net::io_context& ioc, const HttpServerOptions& o) {
  boost::system::error_code ec;
  const auto address = net::ip::make_address(o.host, ec);
  if (!ec) return {address, o.port};
  tcp::resolver resolver(ioc);
  const auto results = resolver.resolve(o.host, std::to_string(o.port), ec);
  if (ec || results.empty())
    throw std::runtime_error("cannot resolve listen host '" + o.host + "': " + (ec ? ec.message() : "no address"));
  return results.begin()->endpoint();
}

void validate(const HttpServerOptions& o) {
  if (o.threads < 1) throw std::invalid_argument("http threads must be at least 1");
  if (o.ws_queue_limit < 1) throw std::invalid_argument("ws_queue_limit must be at least 1 message");
  if (o.header_limit < 1024) throw std::invalid_argument("header_limit must be at least 1024 bytes");
  if (o.read_timeout.count() < 1) throw std::invalid_argument("read_timeout must be at least 1 s");
  if (o.max_connections < 1) throw std::invalid_argument("max_connections must be at least 1");
  if (o.ws_idle_timeout.count() < 1) throw std::invalid_argument("ws_idle_timeout must be at least 1 s");
  if (o.ws_read_message_limit < 64) throw std::invalid_argument("ws_read_message_limit must be at least 64 bytes");
  if (o.body_limit < 1) throw std::invalid_argument("body_limit must be at least 1 byte");
  if (o.upload_body_limit < 1) throw std::invalid_argument("upload_body_limit must be at least 1 byte");
  if (o.max_uploads < 1) throw std::invalid_argument("max_uploads must be at least 1");
  if (o.stream_token_recheck.count() < 10) throw std::invalid_argument("stream_token_recheck must be at least 10 ms");
}

}  // namespace

HttpServer::HttpServer(HttpServerOptions options, RestHandler rest) {
  validate(options);
  state_ = std::make_shared<ServerState>(std::move(options), std::move(rest));
}

HttpServer::~HttpServer() { stop(); }

void HttpServer::set_stream_authorizer(std::function<StreamGrant(const HttpRequest&)> authorizer) {
  if (started_) throw std::logic_error("HttpServer::set_stream_authorizer() after start()");
  state_->authorize_stream = std::move(authorizer);
}

void HttpServer::set_stream_token_check(std::function<std::vector<std::int64_t>()> check) {
  if (started_) throw std::logic_error("HttpServer::set_stream_token_check() after start()");
  state_->stream_tokens = std::move(check);
}

std::uint16_t HttpServer::start() {
  if (started_) throw std::logic_error("HttpServer::start() called twice");
  const auto& o = state_->options;
  ioc_ = std::make_unique<net::io_context>(o.threads);
  const tcp::endpoint endpoint = resolve_endpoint(*ioc_, o);

  tcp::acceptor acceptor(net::make_strand(*ioc_));
  boost::system::error_code ec;
  acceptor.open(endpoint.protocol(), ec);
  if (!ec) acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) acceptor.bind(endpoint, ec);
  if (ec == net::error::address_in_use)
    throw std::runtime_error(host_port(o.host, o.port) + " is in use — pass --listen " + o.host + ":PORT");
  if (!ec) acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error("cannot listen on " + host_port(o.host, o.port) + ": " + ec.message());
  port_ = acceptor.local_endpoint().port();

  listener_ = std::make_shared<Listener>(*ioc_, std::move(acceptor), state_);
  listener_->run();
  if (state_->stream_tokens) {
    token_recheck_ = std::make_shared<StreamTokenRecheck>(*ioc_, state_);
    token_recheck_->run();
  }
  started_ = true;
  threads_.reserve(static_cast<std::size_t>(o.threads));
  for (int i = 0; i < o.threads; ++i)
    threads_.emplace_back([ioc = ioc_.get()] {
      os::set_thread_role("uwbfuse-io", os::ThreadRole::Latency);
      ioc->run();
    });
  return port_;
}

void HttpServer::publish(const std::string& tag, std::string_view source, std::shared_ptr<const std::string> message) {
  if (!message || state_->stopping.load(std::memory_order_acquire)) return;
  state_->hub->publish(tag, source, std::move(message));
}

void HttpServer::publish_event(const std::string& tag, std::string_view channel,
                               std::shared_ptr<const std::string> message) {
  if (!message || state_->stopping.load(std::memory_order_acquire)) return;
  state_->hub->publish_event(tag, channel, std::move(message));
}

void HttpServer::stop() {
  if (!started_ || stopped_) return;
  stopped_ = true;
  state_->stopping.store(true, std::memory_order_release);
  listener_->stop();
  if (token_recheck_) token_recheck_->stop();
  for (const auto& connection : state_->connections.live()) connection->shutdown();
  state_->connections.wait_until_empty(state_->options.stop_grace);

  ioc_->stop();
  for (auto& t : threads_) t.join();
  threads_.clear();
  // A handler still running finishes and posts its answer into the stopped io_context, which
  // drops it; requests still waiting for a worker are dropped here.
  state_->workers.stop();
  // Sessions still open past the grace period: the hub forgets them first (a publish from now on
  // reaches nobody), then the io_context destroys the handlers that own them (and the sockets).
  state_->hub->clear();
  listener_.reset();
  token_recheck_.reset();
  ioc_.reset();
}

HubCounters HttpServer::counters() const { return state_->hub->counters(); }

NetworkCounters HttpServer::network_counters() const {
  const auto& s = *state_;
  NetworkCounters c;
  c.rejected_connections = s.rejected_connections.load();
  c.rejected_connections_per_address = s.rejected_connections_per_address.load();
  c.rate_limited = s.limiter.refused();
  c.rate_clients = s.limiter.clients();
  c.rate_clients_evicted = s.limiter.evicted();
  c.bad_requests = s.bad_requests.load();
  c.uploads_refused = s.uploads_refused.load();
  c.read_timeouts = s.read_timeouts.load();
  c.large_uploads_refused = s.large_bodies_refused.load();
  c.origin_refused = s.origin_refused.load();
  c.stream_auth_refused = s.stream_auth_refused.load();
  c.handler_errors = s.handler_errors.load();
  c.tls_handshake_failures = s.tls_handshake_failures.load();
  c.rest_queue_full = s.workers.refused();
  c.rest_queued = s.workers.queued();
  c.rest_busy = s.workers.busy();
  return c;
}

std::size_t HttpServer::open_connections() const { return state_->connections.size(); }

}  // namespace uwbfuse::server::http
