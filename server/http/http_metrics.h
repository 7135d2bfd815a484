#pragma once
// The network layer's counters and gauges (/metrics uwbfuse_http_*, uwbfuse_ws_*, and /health
// "websocket"; docs/http.md "Counters in /metrics").
#include "server/http/http_server.h"
#include "server/obs/metric.h"

namespace uwbfuse::server::http {

void collect_http(const HttpServer& http, obs::Samples& s);

}  // namespace uwbfuse::server::http
