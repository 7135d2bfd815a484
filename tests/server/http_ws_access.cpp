// Who may open the live stream, through a real server and a real RestApi over a real SQLite store
// with real tokens: Origin (same host, loopback names, the allow-list; foreign -> 403) and, with
// require_read_token, the token as a bearer header or ?token= (401/403 with the error JSON); a
// stream whose token is revoked while it runs is closed.
#include <atomic>
#include <chrono>
#include <thread>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "api_test_util.h"
#include "server/http/http_server.h"
#include "tests/server/http_test_support.h"

namespace ht = uwbfuse::server::http::test;
using uwbfuse::server::http::HttpServer;
using uwbfuse::server::http::HttpServerOptions;

namespace {

struct StreamServer {
  using websocket_response = ht::websocket::response_type;
  uwbfuse::test::ApiFixture fixture;
  HttpServer server;
  std::uint16_t port = 0;

  StreamServer(bool require_read_token, HttpServerOptions o = {})
      : fixture(uwbfuse::server::api::RestApiOptions{require_read_token}),
        server(with_port0(std::move(o)), [this](const uwbfuse::server::HttpRequest& r) { return fixture.api.handle(r); }) {
    server.set_stream_authorizer([this](const uwbfuse::server::HttpRequest& r) { return fixture.api.authorize_stream(r); });
    server.set_stream_token_check([this] { return fixture.api.stream_token_ids(); });
    port = server.start();
    server.publish("T0", "fused", std::make_shared<const std::string>(R"({"type":"fix","tag":"T0","source":"fused"})"));
  }
  static HttpServerOptions with_port0(HttpServerOptions o) {
    o.port = 0;
    return o;
  }
  websocket_response attempt(const std::string& target, const ht::Headers& headers) {
    ht::WsClient c{ht::WsClient::Unconnected{}};
    return c.try_handshake(port, target, headers);
  }
};

std::string error_code_of(const ht::websocket::response_type& r) {
  INFO(r.body());
  return nlohmann::json::parse(r.body()).at("error").at("code");
}

}  // namespace

TEST_CASE("without require_read_token the stream needs no token, but a bad one is refused", "[ws_access]") {
  StreamServer s(false);
  ht::WsClient open(s.port);
  CHECK(open.read().value().find("\"T0\"") != std::string::npos);
  const auto stale = s.attempt("/api/v1/stream", {{"Authorization", "Bearer uwbf_revoked_or_never_was"}});
  CHECK(stale.result_int() == 401);
  CHECK(error_code_of(stale) == "unauthorized");
}

TEST_CASE("with require_read_token the upgrade takes a bearer header or ?token=", "[ws_access]") {
  StreamServer s(true);
  SECTION("missing token: 401 with the error JSON and a challenge") {
    const auto r = s.attempt("/api/v1/stream", {});
    CHECK(r.result_int() == 401);
    CHECK(error_code_of(r) == "unauthorized");
    CHECK(ht::str(r[ht::bh::field::www_authenticate]).rfind("Bearer", 0) == 0);
    CHECK(ht::str(r[ht::bh::field::content_type]) == "application/json");
  }
  SECTION("unknown token: 401 invalid_token") {
    const auto r = s.attempt("/api/v1/stream?token=uwbf_nope", {});
    CHECK(r.result_int() == 401);
    CHECK(ht::str(r[ht::bh::field::www_authenticate]).find("invalid_token") != std::string::npos);
  }
  SECTION("a header that is not Bearer: 401") {
    const auto r = s.attempt("/api/v1/stream", {{"Authorization", "Basic dXNlcjpwYXNz"}});
    CHECK(r.result_int() == 401);
  }
  SECTION("the token twice in the query: 400") {
    const auto r = s.attempt("/api/v1/stream?token=" + s.fixture.reader + "&token=" + s.fixture.reader, {});
    CHECK(r.result_int() == 400);
  }
  SECTION("read token as a header: streaming") {
    ht::WsClient c(s.port, "/api/v1/stream", {{"Authorization", "Bearer " + s.fixture.reader}});
    CHECK(c.read().value().find("\"T0\"") != std::string::npos);
  }
  SECTION("admin token in the query, with a subscription: streaming") {
    ht::WsClient c(s.port, "/api/v1/stream?tags=T0&token=" + s.fixture.admin, {});
    CHECK(c.read().value().find("\"T0\"") != std::string::npos);
  }
  SECTION("a revoked token is refused on the next upgrade") {
    REQUIRE(s.fixture.store.revoke_token(2));  // the reader (the admin was created first)
    CHECK(s.attempt("/api/v1/stream", {{"Authorization", "Bearer " + s.fixture.reader}}).result_int() == 401);
  }
  CHECK(s.server.network_counters().rejected_connections == 0);
}

TEST_CASE("Origin: same host and loopback names pass, a foreign origin gets 403", "[ws_access]") {
  StreamServer s(false);
  for (const char* origin :
       {"http://127.0.0.1:8080", "http://127.1.2.3:9000", "http://localhost:3000", "https://LOCALHOST", "http://[::1]:8080"}) {
    INFO(origin);
    ht::WsClient c(s.port, "/api/v1/stream", {{"Origin", origin}});
    CHECK(c.read().has_value());
  }
  for (const char* origin : {"http://evil.example", "http://127.0.0.1.evil.example", "null", "http://localhost@evil.example"}) {
    INFO(origin);
    const auto r = s.attempt("/api/v1/stream", {{"Origin", origin}});
    CHECK(r.result_int() == 403);
    CHECK(error_code_of(r) == "forbidden_origin");
  }
  CHECK(s.server.network_counters().origin_refused == 4);
  // The Origin check comes before the token: a foreign page learns nothing about tokens.
  StreamServer locked(true);
  CHECK(locked.attempt("/api/v1/stream", {{"Origin", "http://evil.example"}}).result_int() == 403);
}

TEST_CASE("the Origin allow-list admits exactly the listed origins", "[ws_access]") {
  HttpServerOptions o;
  o.allowed_origins = {"https://dash.example.com:8443"};
  StreamServer s(false, o);
  ht::WsClient ok(s.port, "/api/v1/stream", {{"Origin", "https://dash.example.com:8443"}});
  CHECK(ok.read().has_value());
  CHECK(s.attempt("/api/v1/stream", {{"Origin", "https://dash.example.com"}}).result_int() == 403);
  CHECK(s.attempt("/api/v1/stream", {{"Origin", "http://dash.example.com:8443"}}).result_int() == 403);

  HttpServerOptions any;
  any.allowed_origins = {"*"};
  StreamServer open(false, any);
  ht::WsClient c(open.port, "/api/v1/stream", {{"Origin", "http://anything.example"}});
  CHECK(c.read().has_value());
}

TEST_CASE("revoking a token closes the streams it opened (1008), and only those", "[ws_access]") {
  StreamServer s(true);
  ht::WsClient reader(s.port, "/api/v1/stream?token=" + s.fixture.reader, {});
  ht::WsClient admin(s.port, "/api/v1/stream", {{"Authorization", "Bearer " + s.fixture.admin}});
  REQUIRE(reader.read().has_value());  // the snapshot
  REQUIRE(admin.read().has_value());
  // Fixes keep coming, so a stream that is not closed keeps returning messages.
  std::atomic<bool> publishing{true};
  std::thread publisher([&] {
    while (publishing) {
      s.server.publish("T0", "fused", std::make_shared<const std::string>(R"({"type":"fix","tag":"T0","source":"fused"})"));
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  REQUIRE(s.fixture.store.revoke_token(2));  // the reader (the admin was created first)
  const auto revoked_at = std::chrono::steady_clock::now();
  const auto limit = std::chrono::seconds(5);  // a guard against hanging, not a speed requirement
  while (reader.read() && std::chrono::steady_clock::now() - revoked_at < limit) {
  }
  const bool closed_in_time = std::chrono::steady_clock::now() - revoked_at < limit;
  int admin_messages = 0;
  for (; admin_messages < 5 && admin.read(); ++admin_messages) {
  }
  publishing = false;
  publisher.join();
  CHECK(closed_in_time);
  CHECK(reader.closed());
  CHECK(reader.close_code() == 1008);
  CHECK(reader.close_reason() == "token revoked");
  CHECK(admin_messages == 5);  // the admin's token is still good: its stream goes on
  CHECK_FALSE(admin.closed());
  CHECK(s.server.counters().closed_revoked == 1);
}
