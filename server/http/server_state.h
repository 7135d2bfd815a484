#pragma once
// What every session of one HttpServer shares; sessions hold it by shared_ptr so it outlives them.
// Guards: the const members and the two callbacks are set before start() and only read after;
// ConnectionTracker, RateLimiter, RestWorkers and the hub each guard themselves with a mutex; the
// flags and counters are atomics.
#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "server/http/connection_tracker.h"
#include "server/http/origin_policy.h"
#include "server/http/rate_limiter.h"
#include "server/http/rest_types.h"
#include "server/http/rest_workers.h"
#include "server/http/server_options.h"
#include "server/http/static_files.h"
#include "server/http/websocket_hub.h"

namespace uwbfuse::server::http {

// Decides whether a WebSocket upgrade may proceed (RestApi::authorize_stream). Called on a REST
// worker thread.
using StreamAuthorizer = std::function<StreamGrant(const HttpRequest&)>;
// The ids of the tokens open streams may still run on, sorted (RestApi::stream_token_ids). Called
// on a REST worker thread.
using StreamTokenCheck = std::function<std::vector<std::int64_t>()>;

struct ServerState {
  ServerState(HttpServerOptions opts, RestHandler handler)
      : options(std::move(opts)),
        rest(std::move(handler)),
        files(options.web_root),
        hub(std::make_shared<WebsocketHub>(options.stream_key_limit)),
        connections(options.max_connections),
        limiter(options.rate_limit, options.rate_burst, options.rate_clients),
        origins(options.host, options.allowed_origins),
        workers(options.rest_workers, options.rest_queue_limit) {}

  const HttpServerOptions options;
  const RestHandler rest;
  StreamAuthorizer authorize_stream;  // set before start(); empty = no token check
  StreamTokenCheck stream_tokens;     // set before start(); empty = streams never re-checked
  const StaticFiles files;
  const std::shared_ptr<WebsocketHub> hub;
  ConnectionTracker connections;
  RateLimiter limiter;
  const OriginPolicy origins;
  RestWorkers workers;
  std::atomic<bool> stopping{false};
  std::atomic<std::uint64_t> rejected_connections{0};  // over max_connections or the per-address cap
  std::atomic<std::uint64_t> rejected_connections_per_address{0};  // of those, over the per-address cap
  std::atomic<std::uint64_t> handler_errors{0};        // RestHandler or next_chunk threw
  std::atomic<std::uint64_t> bad_requests{0};          // malformed HTTP, 413, 431
  // IMU upload bodies (POST /api/v1/imu/...) held now, received or being handled; at most
  // options.max_uploads (429 beyond). Separate from large_bodies below, which bound floor plans.
  std::atomic<std::size_t> uploads{0};
  std::atomic<std::uint64_t> uploads_refused{0};       // 429: max_uploads were held already
  // Requests now reading or holding a body over options.body_limit (a floor plan, up to 20 MiB
  // each); at most kMaxLargeBodies at once (503 beyond), so floor plans cannot take the memory of the process.
  static constexpr int kMaxLargeBodies = 2;
  std::atomic<int> large_bodies{0};
  std::atomic<std::uint64_t> large_bodies_refused{0};  // 503s for that limit
  std::atomic<std::uint64_t> read_timeouts{0};         // a request not complete within read_timeout
  std::atomic<std::uint64_t> origin_refused{0};        // WebSocket upgrades from a foreign Origin
  std::atomic<std::uint64_t> stream_auth_refused{0};   // WebSocket upgrades refused for the token
  std::atomic<std::uint64_t> tls_handshake_failures{0};  // TLS: failed or timed-out handshakes, plain HTTP
};

}  // namespace uwbfuse::server::http
