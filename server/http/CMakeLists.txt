# Network layer: Boost.Beast listener, HTTP and WebSocket sessions, WebSocket hub, static files.
add_library(uwbfuse_http STATIC
  chunked_writer.cpp
  connection_tracker.cpp
  http_decisions.cpp
  http_server.cpp
  http_metrics.cpp
  http_session.cpp
  listener.cpp
  origin_policy.cpp
  rate_limiter.cpp
  request_target.cpp
  response_headers.cpp
  rest_bridge.cpp
  rest_workers.cpp
  send_queue.cpp
  static_files.cpp
  tls_context.cpp
  stream_filter.cpp
  stream_token_recheck.cpp
  websocket_hub.cpp
  websocket_session.cpp
)
target_include_directories(uwbfuse_http PUBLIC ${UWBFUSE_SOURCE_DIR})
# TLS (serve --tls-cert/--tls-key): boost/asio/ssl over OpenSSL (Debian: libssl-dev).
find_package(OpenSSL REQUIRED)
target_link_libraries(uwbfuse_http PUBLIC Boost::system Boost::headers Threads::Threads OpenSSL::SSL OpenSSL::Crypto uwbfuse_log uwbfuse_os uwbfuse_obs
                                   PRIVATE nlohmann_json::nlohmann_json)
target_compile_features(uwbfuse_http PUBLIC cxx_std_20)
