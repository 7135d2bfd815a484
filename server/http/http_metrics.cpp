#include "server/http/http_metrics.h"

namespace uwbfuse::server::http {
namespace {

using obs::counter;
using obs::gauge;

constexpr obs::Metric kConnections = gauge("uwbfuse_http_connections", "open HTTP and WebSocket connections");
constexpr obs::Metric kRefused = counter("uwbfuse_http_connections_refused_total", "connections refused over --max-connections or --max-connections-per-address (503)");
constexpr obs::Metric kRefusedPerAddress = counter("uwbfuse_http_connections_refused_per_address_total", "of those, connections refused over --max-connections-per-address (503)");
constexpr obs::Metric kRateLimited = counter("uwbfuse_http_rate_limited_total", "requests answered 429 by the per-client rate limit");
constexpr obs::Metric kRateClients = gauge("uwbfuse_http_rate_clients", "client addresses in the rate limiter's table");
constexpr obs::Metric kRateEvicted = counter("uwbfuse_http_rate_clients_evicted_total", "addresses forgotten because the rate table was full");
constexpr obs::Metric kUploadsRefused = counter("uwbfuse_http_uploads_refused_total", "upload requests refused with 429: --max-uploads were held already");
constexpr obs::Metric kBadRequests = counter("uwbfuse_http_bad_requests_total", "malformed requests, bodies over the limit (413), headers over the limit (431)");
constexpr obs::Metric kLargeUploadsRefused = counter("uwbfuse_http_large_uploads_refused_total", "floor plan uploads answered 503 because two large bodies were already being read or held");
constexpr obs::Metric kReadTimeouts = counter("uwbfuse_http_read_timeouts_total", "connections closed because a request was not complete within --read-timeout");
constexpr obs::Metric kWsRefused = counter("uwbfuse_http_ws_refused_total", "WebSocket upgrades refused");
constexpr obs::Metric kTlsFailures = counter("uwbfuse_http_tls_handshake_failures_total", "TLS handshakes that failed or timed out (--read-timeout), and plain HTTP sent to the TLS port");
constexpr obs::Metric kHandlerErrors = counter("uwbfuse_http_handler_errors_total", "REST handlers or streamed bodies that threw");
constexpr obs::Metric kRestQueueFull = counter("uwbfuse_http_rest_queue_full_total", "REST requests answered 503 because the worker queue was full");
constexpr obs::Metric kRestQueueDepth = gauge("uwbfuse_http_rest_queue_depth", "REST requests waiting for a worker");
constexpr obs::Metric kRestBusy = gauge("uwbfuse_http_rest_busy_workers", "REST workers running a handler");
constexpr obs::Metric kWsClients = gauge("uwbfuse_ws_clients", "WebSocket clients connected", "", "websocket/clients");
constexpr obs::Metric kWsSent = counter("uwbfuse_ws_messages_sent_total", "WebSocket messages written (a batch frame counts each fix)", "websocket/sent");
constexpr obs::Metric kWsDropped = counter("uwbfuse_ws_dropped_total", "queued fixes replaced by a newer one of the same tag and source (slow clients)", "websocket/dropped");
constexpr obs::Metric kWsClosedSlow = counter("uwbfuse_ws_closed_slow_total", "WebSocket clients closed 1008 for being too slow", "websocket/closed_slow");
constexpr obs::Metric kWsClosedRevoked = counter("uwbfuse_ws_closed_revoked_total", "WebSocket clients closed 1008 because their token was revoked", "websocket/closed_revoked");
constexpr obs::Metric kWsFrames = counter("uwbfuse_ws_frames_sent_total", "WebSocket frames written (a batch frame counts once)", "websocket/frames_sent");
constexpr obs::Metric kWsPublished = counter("uwbfuse_ws_published_total", "fixes published to the WebSocket hub", "websocket/published");
constexpr obs::Metric kWsWakeups = counter("uwbfuse_ws_write_wakeups_total", "client writes scheduled (posts to a client's strand)");

}  // namespace

void collect_http(const HttpServer& http, obs::Samples& s) {
  const auto hub = http.counters();
  const auto net = http.network_counters();
  s.add(kConnections, http.open_connections());
  s.add(kRefused, net.rejected_connections);
  s.add(kRefusedPerAddress, net.rejected_connections_per_address);
  s.add(kRateLimited, net.rate_limited);
  s.add(kRateClients, net.rate_clients);
  s.add(kRateEvicted, net.rate_clients_evicted);
  s.add(kUploadsRefused, net.uploads_refused);
  s.add(kBadRequests, net.bad_requests);
  s.add(kLargeUploadsRefused, net.large_uploads_refused);
  s.add(kReadTimeouts, net.read_timeouts);
  s.add(kWsRefused, net.origin_refused, {{"reason", "origin"}});
  s.add(kWsRefused, net.stream_auth_refused, {{"reason", "token"}});
  s.add(kTlsFailures, net.tls_handshake_failures);
  s.add(kHandlerErrors, net.handler_errors);
  s.add(kRestQueueFull, net.rest_queue_full);
  s.add(kRestQueueDepth, net.rest_queued);
  s.add(kRestBusy, net.rest_busy);
  s.add(kWsClients, hub.clients);
  s.add(kWsSent, hub.messages_sent);
  s.add(kWsDropped, hub.dropped);
  s.add(kWsClosedSlow, hub.closed_slow);
  s.add(kWsClosedRevoked, hub.closed_revoked);
  s.add(kWsFrames, hub.frames_sent);
  s.add(kWsPublished, hub.published);
  s.add(kWsWakeups, hub.write_wakeups);
}

}  // namespace uwbfuse::server::http
