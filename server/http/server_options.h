#pragma once
// Every limit of the network layer in one place; docs/http.md explains each, its unit and default.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace boost::asio::ssl {
class context;
}

namespace uwbfuse::server::http {

struct HttpServerOptions {
  std::string host = "127.0.0.1";
  std::uint16_t port = 8080;  // 0 = an ephemeral port, see HttpServer::start()
  std::string web_root;       // static files; empty = serve none (404)
  int threads = 1;            // io threads
  // TLS (make_tls_context, tls_context.h): set = every connection speaks HTTPS / WSS, the TLS
  // handshake bounded by read_timeout; null = plain HTTP.
  std::shared_ptr<boost::asio::ssl::context> tls;

  std::size_t body_limit = 1 << 20;        // bytes per request body, larger -> 413
  // POST to an upload route (/api/v1/imu/...: files as JSON text): its own body limit, and at most
  // max_uploads such bodies held at once (being received or handled); one more gets 429.
  std::size_t upload_body_limit = 64u << 20;
  std::size_t max_uploads = 1;
  std::size_t header_limit = 16 * 1024;    // bytes of request line + headers, larger -> 431
  std::chrono::seconds read_timeout{30};   // each HTTP read/write and WebSocket handshake
  std::chrono::seconds ws_idle_timeout{30};  // WebSocket: ping after half of it, drop after all of it
  std::size_t ws_queue_limit = 256;        // messages queued per WebSocket client
  std::size_t ws_read_message_limit = 4096;  // bytes per client->server WebSocket message
  std::size_t stream_key_limit = 4096;     // distinct (tag, source) keys kept for the snapshot
  std::size_t max_connections = 512;       // open HTTP + WebSocket connections; more get 503
  // Open connections from one remote address; more get 503, so one client (or a flood from one
  // host) cannot take every slot and lock the others out until its reads time out.
  std::size_t max_connections_per_address = 128;
  std::chrono::milliseconds stop_grace{2000};  // stop(): how long in-flight work may finish
  // How often the tokens of open streams are checked again (a revoked token's streams end
  // within about this long); see StreamTokenRecheck.
  std::chrono::milliseconds stream_token_recheck{500};

  // Per remote address token bucket over every HTTP request (WebSocket upgrades included).
  double rate_limit = 200;          // requests/s refilled; 0 = no limit
  double rate_burst = 400;          // requests a client may make at once (bucket size)
  std::size_t rate_clients = 4096;  // addresses remembered; the least recently seen is forgotten

  // Origins a WebSocket upgrade may come from besides the listen host and loopback names, exactly
  // as browsers send them ("https://dash.example.com:8443"); "*" allows any.
  std::vector<std::string> allowed_origins;

  std::size_t rest_workers = 2;       // threads running REST handlers (database queries)
  std::size_t rest_queue_limit = 64;  // REST requests waiting for a worker; more get 503
};

}  // namespace uwbfuse::server::http
