// Hostile and broken input against the real server with the real REST API over a real SQLite
// store: each gets its proper answer, and afterwards the server still answers correctly.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "api_test_util.h"
#include "server/http/http_server.h"
#include "tests/server/http_test_support.h"

namespace ht = uwbfuse::server::http::test;
using uwbfuse::server::http::HttpServer;
using uwbfuse::server::http::HttpServerOptions;

namespace {

// The status of whatever the server answers to `bytes`, or 0 if it closed without an answer.
unsigned raw_status(std::uint16_t port, const std::string& bytes) {
  try {
    return ht::raw_request(port, bytes).result_int();
  } catch (const std::exception&) {
    return 0;
  }
}

std::string error_code(const ht::Response& r) {
  INFO(r.body());
  return nlohmann::json::parse(r.body()).at("error").at("code");
}

}  // namespace

TEST_CASE("malformed HTTP, huge headers, bad parameters, SQL-looking strings and big frames leave the server correct",
          "[abuse]") {
  uwbfuse::test::ApiFixture fx;
  HttpServerOptions o;
  o.port = 0;
  o.read_timeout = std::chrono::seconds(5);
  o.rate_limit = 0;  // this test is one client making many requests on purpose
  HttpServer server(o, [&fx](const uwbfuse::server::HttpRequest& r) { return fx.api.handle(r); });
  server.set_stream_authorizer([&fx](const uwbfuse::server::HttpRequest& r) { return fx.api.authorize_stream(r); });
  const auto port = server.start();
  const auto baseline = ht::get(port, "/api/v1/fixes?limit=1000");
  REQUIRE(baseline.result_int() == 200);
  const std::size_t fixes_before = nlohmann::json::parse(baseline.body()).at("fixes").size();
  REQUIRE(fixes_before == 250);

  // Malformed request lines and headers: 400, never a hang or a crash.
  for (const std::string& bad : {std::string("GARBAGE\r\n\r\n"), std::string("GET / HTTP/9.9\r\n\r\n"),
                                std::string("GET /\r\nHost: x\r\n\r\n"), std::string("GET / HTTP/1.1\r\nBad Header\r\n\r\n"),
                                std::string("GET / HTTP/1.1\r\nContent-Length: -5\r\n\r\n"),
                                std::string("GET / HTTP/1.1\r\nContent-Length: 99999999999999999999\r\n\r\n"),
                                std::string("POST /api/v1/runs HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\nZZZ\r\n"),
                                std::string("\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03", 11) + std::string(64, '\0') + "\r\n\r\n"}) {
    INFO(bad.substr(0, 40));
    CHECK(raw_status(port, bad) == 400);
  }
  // Huge headers: 431; a huge body: 413 (before the handler runs).
  CHECK(raw_status(port, "GET / HTTP/1.1\r\nHost: x\r\nX-Big: " + std::string(64 * 1024, 'a') + "\r\n\r\n") == 431);
  std::string many_headers = "GET / HTTP/1.1\r\nHost: x\r\n";
  for (int i = 0; i < 2000; ++i) many_headers += "X-" + std::to_string(i) + ": y\r\n";
  CHECK(raw_status(port, many_headers + "\r\n") == 431);
  // The server refuses on the Content-Length, answers, reads on for at most 1 MiB and closes; a
  // client still pushing the rest of 2 MiB then gets a reset (and may lose the answer), so only the
  // first 64 KiB of the body is sent.
  CHECK(raw_status(port, "POST /api/v1/reference-points HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + fx.admin +
                             "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(2 << 20) +
                             "\r\n\r\n" + std::string(64 * 1024, '{')) == 413);

  // Invalid parameters: 400 naming the parameter.
  for (const char* target : {"/api/v1/fixes?limit=-1", "/api/v1/fixes?limit=abc", "/api/v1/fixes?from=yesterday",
                             "/api/v1/fixes?source=imu", "/api/v1/runs/0", "/api/v1/runs/99999999999999999999999"}) {
    INFO(target);
    const auto r = ht::get(port, target);
    CHECK(r.result_int() == 400);
    CHECK(error_code(r) == "bad_parameter");
  }
  // Bad percent-escapes and path tricks.
  CHECK(ht::get(port, "/api/v1/fixes?tag=%zz").result_int() == 400);
  CHECK(ht::get(port, "/%2e%2e/%2e%2e/etc/passwd").result_int() == 400);

  // SQL-looking strings are values, not SQL: no rows match, nothing is dropped.
  for (const char* injection : {"%27%20OR%201%3D1%20--", "T0%27%3B%20DROP%20TABLE%20fixes%3B%20--",
                                "%22%20UNION%20SELECT%20*%20FROM%20api_tokens%20--"}) {
    INFO(injection);
    const auto r = ht::get(port, std::string("/api/v1/fixes?tag=") + injection);
    CHECK(r.result_int() == 200);
    CHECK(nlohmann::json::parse(r.body()).at("fixes").empty());
  }
  const auto stats = ht::get(port, "/api/v1/stats?run=1%20OR%201%3D1");
  CHECK(stats.result_int() == 400);

  // A bad subscription, a foreign origin, and a WebSocket frame over the limit (1009).
  {
    ht::WsClient c{ht::WsClient::Unconnected{}};
    CHECK(c.try_handshake(port, "/api/v1/stream?tags=%27%3BDROP", {}).result_int() == 400);
  }
  {
    ht::WsClient c{ht::WsClient::Unconnected{}};
    CHECK(c.try_handshake(port, "/api/v1/stream", {{"Origin", "http://attacker.example"}}).result_int() == 403);
  }
  {
    ht::WsClient c(port);
    // Twice the 4 KiB limit, small enough to be in the kernel's buffers before the server refuses
    // it (a client still writing when the server closes gets a broken pipe, not the close frame).
    c.write(std::string(8 * 1024, 'x'));
    while (c.read()) {
    }
    CHECK(c.close_code() == 1009);
  }

  // Still up, still correct: the same data, WebSocket still streaming, counters consistent.
  const auto after = ht::get(port, "/api/v1/fixes?limit=1000");
  REQUIRE(after.result_int() == 200);
  CHECK(nlohmann::json::parse(after.body()).at("fixes").size() == fixes_before);
  CHECK(ht::get(port, "/api/v1/health").result_int() == 200);
  ht::WsClient ws(port);
  server.publish("T9", "fused", std::make_shared<const std::string>(R"({"type":"fix","tag":"T9"})"));
  CHECK(ws.read().value().find("T9") != std::string::npos);
  CHECK(server.network_counters().bad_requests >= 11);
  CHECK(server.network_counters().handler_errors == 0);
  REQUIRE(ht::eventually([&] { return server.open_connections() == 1; }));
}
