#pragma once
// The network layer of uwbfuse: one port for the dashboard's static files, the REST API and the
// live WebSocket stream. See docs/http.md for the roles, limits and overflow policy.
#include <boost/asio/io_context.hpp>
#include <cstdint>
#include <functional>
#include <optional>
#include <memory>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "server/http/rest_types.h"
#include "server/http/server_options.h"
#include "server/http/websocket_hub.h"

namespace uwbfuse::server::http {

struct ServerState;
class Listener;
class StreamTokenRecheck;

// What the network layer counted besides the stream (HubCounters); for /metrics.
struct NetworkCounters {
  std::uint64_t rejected_connections = 0;  // over max_connections or the per-address cap (503 and closed)
  std::uint64_t rejected_connections_per_address = 0;  // of those, over max_connections_per_address
  std::uint64_t rate_limited = 0;          // requests answered 429
  std::size_t rate_clients = 0;            // addresses in the rate limiter's table now
  std::uint64_t rate_clients_evicted = 0;  // addresses forgotten because the table was full
  std::uint64_t bad_requests = 0;          // malformed HTTP, 413, 431
  std::uint64_t uploads_refused = 0;       // 429: max_uploads upload bodies were held already
  std::uint64_t read_timeouts = 0;         // connections closed: a request begun but not complete within read_timeout
  std::uint64_t large_uploads_refused = 0; // floor plan uploads answered 503: kMaxLargeBodies in progress
  std::uint64_t origin_refused = 0;        // WebSocket upgrades from a foreign Origin (403)
  std::uint64_t stream_auth_refused = 0;   // WebSocket upgrades refused for the token (401/403)
  std::uint64_t handler_errors = 0;        // REST handler or streamed body threw
  std::uint64_t tls_handshake_failures = 0;  // TLS: handshakes failed or timed out, plain HTTP refused
  std::uint64_t rest_queue_full = 0;       // REST requests answered 503 (workers' queue full)
  std::size_t rest_queued = 0;             // REST tasks waiting for a worker now
  std::size_t rest_busy = 0;               // workers running a handler now
};

class HttpServer {
 public:
  HttpServer(HttpServerOptions options, RestHandler rest);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds and listens (port 0 = ephemeral), starts the io threads, returns the bound port.
  // Throws std::runtime_error with a message fit for the user, e.g.
  // "127.0.0.1:8080 is in use — pass --listen 127.0.0.1:PORT". Call once.
  std::uint16_t start();

  // Before start(): who may open the WebSocket stream (serve passes RestApi::authorize_stream).
  // Without one, every upgrade that passes the Origin check is accepted.
  void set_stream_authorizer(std::function<StreamGrant(const HttpRequest&)> authorizer);
  // Before start(): the ids of the tokens open streams may still run on, sorted (serve passes
  // RestApi::stream_token_ids); a stream on any other token is closed 1008 within
  // options.stream_token_recheck. Without one, streams are never checked again.
  void set_stream_token_check(std::function<std::vector<std::int64_t>()> check);

  // Thread-safe and non-blocking (called by the pipeline for every fix): stores `message` as the
  // latest for (tag, source) and fans it out to every WebSocket client. No-op after stop().
  void publish(const std::string& tag, std::string_view source, std::shared_ptr<const std::string> message);
  // The same for an event that is no fix (a zone enter/exit; WebsocketHub::publish_event).
  void publish_event(const std::string& tag, std::string_view channel, std::shared_ptr<const std::string> message);

  // Stops accepting, closes every WebSocket with 1001 going away, lets in-flight answers finish
  // for up to options.stop_grace, then ends every connection and joins the threads. Idempotent.
  void stop();

  HubCounters counters() const;
  NetworkCounters network_counters() const;
  std::size_t open_connections() const;
  std::uint16_t port() const { return port_; }

 private:
  // The owner's thread only (start, stop, the destructor); the io threads and sessions share
  // only state_, whose fields guard themselves (server_state.h).
  std::shared_ptr<ServerState> state_;
  std::unique_ptr<boost::asio::io_context> ioc_;
  std::shared_ptr<Listener> listener_;
  std::shared_ptr<StreamTokenRecheck> token_recheck_;
  std::vector<std::thread> threads_;
  std::uint16_t port_ = 0;
  bool started_ = false;
  bool stopped_ = false;
};

}  // namespace uwbfuse::server::http
