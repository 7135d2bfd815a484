// Limits through a real server: the connection cap (503, then recovery), the per-client rate
// limit (429 with Retry-After, then recovery), and the token bucket itself against a known clock.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <mutex>
#include <string>
#include <vector>

#include "server/http/http_server.h"
#include "server/log/logger.h"
#include "server/http/rate_limiter.h"
#include "tests/server/http_test_support.h"

using namespace uwbfuse::server;
using namespace uwbfuse::server::http;
using namespace uwbfuse::server::http::test;

namespace {

RestHandler ok_handler() {
  return [](const HttpRequest&) {
    HttpResponse r;
    r.body = R"({"ok":true})";
    return r;
  };
}

HttpServerOptions base_options() {
  HttpServerOptions o;
  o.port = 0;
  o.read_timeout = std::chrono::seconds(30);
  return o;
}

// Sends one GET on an open keep-alive connection and reads the answer.
Response get_on(tcp::socket& socket, beast::flat_buffer& buffer, const std::string& target) {
  bh::request<bh::empty_body> req{bh::verb::get, target, 11};
  req.set(bh::field::host, "127.0.0.1");
  bh::write(socket, req);
  return read_response(socket, buffer);
}

}  // namespace

TEST_CASE("the token bucket admits the burst, refuses, and refills at the rate", "[limits]") {
  using namespace std::chrono;
  RateLimiter limiter(10, 5, 100);  // 10 requests/s, burst 5
  const auto t0 = RateLimiter::Clock::time_point{} + hours(1);
  for (int i = 0; i < 5; ++i) CHECK(limiter.admit("a", t0).allowed);
  const auto refused = limiter.admit("a", t0);
  CHECK_FALSE(refused.allowed);
  CHECK(refused.first_refusal);
  CHECK(refused.retry_after == seconds(1));  // 0.1 s to the next token, rounded up to whole seconds
  CHECK_FALSE(limiter.admit("a", t0).first_refusal);
  CHECK(limiter.admit("b", t0).allowed);  // buckets are per client
  // 0.25 s later: 2.5 tokens back, so exactly two more requests.
  CHECK(limiter.admit("a", t0 + milliseconds(250)).allowed);
  CHECK(limiter.admit("a", t0 + milliseconds(250)).allowed);
  CHECK_FALSE(limiter.admit("a", t0 + milliseconds(250)).allowed);
  // Never more than the burst, however long the pause.
  int admitted = 0;
  for (int i = 0; i < 20; ++i) admitted += limiter.admit("a", t0 + hours(1)).allowed;
  CHECK(admitted == 5);
  CHECK(limiter.refused() == 3 + 15);
}

TEST_CASE("Retry-After covers the wait for one token at a slow rate", "[limits]") {
  RateLimiter limiter(0.25, 1, 10);  // one request per 4 s
  const auto t0 = RateLimiter::Clock::time_point{} + std::chrono::hours(1);
  CHECK(limiter.admit("a", t0).allowed);
  const auto d = limiter.admit("a", t0 + std::chrono::milliseconds(500));
  CHECK_FALSE(d.allowed);
  CHECK(d.retry_after == std::chrono::seconds(4));  // 3.5 s, rounded up
  CHECK(limiter.admit("a", t0 + std::chrono::milliseconds(4001)).allowed);
}

TEST_CASE("the client table is bounded and forgets the least recently seen address", "[limits]") {
  RateLimiter limiter(1, 1, 3);
  const auto t0 = RateLimiter::Clock::time_point{} + std::chrono::hours(1);
  for (const char* c : {"a", "b", "c"}) CHECK(limiter.admit(c, t0).allowed);
  CHECK_FALSE(limiter.admit("a", t0).allowed);  // a is now the most recent
  CHECK(limiter.admit("d", t0).allowed);        // evicts b, the least recently seen
  CHECK(limiter.clients() == 3);
  CHECK(limiter.evicted() == 1);
  CHECK(limiter.admit("b", t0).allowed);        // b returns with a full bucket (evicts c)
  CHECK_FALSE(limiter.admit("a", t0).allowed);  // a was kept, still empty
}

TEST_CASE("a burst beyond the rate limit gets 429 with Retry-After, then recovers", "[limits]") {
  auto o = base_options();
  o.rate_limit = 4;  // requests/s
  o.rate_burst = 10;
  HttpServer server(o, ok_handler());
  const auto port = server.start();

  net::io_context ioc;
  tcp::socket socket = connect_to(ioc, port);
  beast::flat_buffer buffer;
  int ok = 0, limited = 0;
  Response first_429;
  for (int i = 0; i < 30; ++i) {
    Response r = get_on(socket, buffer, "/api/v1/anything");
    if (r.result_int() == 200) ++ok;
    if (r.result_int() == 429) {
      if (limited++ == 0) first_429 = r;
    }
  }
  // 30 requests in far less than a second: the burst of 10, perhaps one refilled, the rest refused.
  CHECK(ok >= 10);
  CHECK(ok <= 12);
  CHECK(ok + limited == 30);
  CHECK(first_429.result_int() == 429);
  CHECK(std::stoi(str(first_429[bh::field::retry_after])) >= 1);
  const auto j = nlohmann::json::parse(first_429.body());
  CHECK(j.at("error").at("code") == "rate_limited");
  CHECK(j.at("error").at("message").get<std::string>().find("retry after") != std::string::npos);
  CHECK(server.network_counters().rate_limited == static_cast<std::uint64_t>(limited));
  CHECK(server.network_counters().rate_clients == 1);

  // The keep-alive connection survived the refusals; after the advertised wait it is served again.
  std::this_thread::sleep_for(std::chrono::seconds(std::stoi(str(first_429[bh::field::retry_after]))));
  CHECK(get_on(socket, buffer, "/api/v1/anything").result_int() == 200);
}

TEST_CASE("a rate limit of 0 is off", "[limits]") {
  auto o = base_options();
  o.rate_limit = 0;
  HttpServer server(o, ok_handler());
  const auto port = server.start();
  net::io_context ioc;
  tcp::socket socket = connect_to(ioc, port);
  beast::flat_buffer buffer;
  for (int i = 0; i < 500; ++i) REQUIRE(get_on(socket, buffer, "/api/v1/x").result_int() == 200);
  CHECK(server.network_counters().rate_limited == 0);
}

TEST_CASE("connections beyond max_connections get 503 and a close; a freed place is usable", "[limits]") {
  auto o = base_options();
  o.max_connections = 2;
  HttpServer server(o, ok_handler());
  const auto port = server.start();

  net::io_context ioc;
  tcp::socket a = connect_to(ioc, port), b = connect_to(ioc, port);
  REQUIRE(eventually([&] { return server.open_connections() == 2; }));

  // The third is answered 503 without having sent anything, and closed.
  tcp::socket c = connect_to(ioc, port);
  beast::flat_buffer buffer;
  const Response refused = read_response(c, buffer);
  CHECK(refused.result_int() == 503);
  CHECK(str(refused[bh::field::retry_after]) == "1");
  CHECK(nlohmann::json::parse(refused.body()).at("error").at("code") == "too_many_connections");
  char byte;
  beast::error_code ec;
  c.read_some(net::buffer(&byte, 1), ec);
  CHECK(ec == net::error::eof);
  CHECK(server.network_counters().rejected_connections == 1);

  // The two admitted connections work, and once one closes a new one is admitted.
  beast::flat_buffer ba;
  CHECK(get_on(a, ba, "/api/v1/x").result_int() == 200);
  a.shutdown(tcp::socket::shutdown_both, ec);
  a.close(ec);
  REQUIRE(eventually([&] { return server.open_connections() == 1; }));
  CHECK(get(port, "/api/v1/x").result_int() == 200);
  CHECK(server.network_counters().rejected_connections == 1);
}

TEST_CASE("one address cannot take every connection: a per-address cap, other addresses still served",
          "[limits]") {
  auto o = base_options();
  o.host = "0.0.0.0";  // reachable from 127.0.0.1 and from 127.0.0.2 (both loopback)
  o.max_connections = 10;
  o.max_connections_per_address = 3;
  HttpServer server(o, ok_handler());
  const auto port = server.start();

  net::io_context ioc;
  const auto from = [&](const char* address) {
    tcp::socket s(ioc);
    s.open(tcp::v4());
    s.bind(tcp::endpoint(net::ip::make_address(address), 0));
    s.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
    return s;
  };
  std::vector<tcp::socket> held;
  for (int i = 0; i < 3; ++i) held.push_back(from("127.0.0.1"));
  REQUIRE(eventually([&] { return server.open_connections() == 3; }));

  // A fourth from the same address: 503 naming the cap, and closed.
  tcp::socket extra = from("127.0.0.1");
  beast::flat_buffer buffer;
  const Response refused = read_response(extra, buffer);
  CHECK(refused.result_int() == 503);
  const auto j = nlohmann::json::parse(refused.body());
  CHECK(j.at("error").at("code") == "too_many_connections");
  CHECK(j.at("error").at("message").get<std::string>().find("this address has its maximum of 3") != std::string::npos);
  CHECK(server.network_counters().rejected_connections_per_address == 1);
  CHECK(server.network_counters().rejected_connections == 1);

  // Another address is served meanwhile (the global cap of 10 is far).
  tcp::socket other = from("127.0.0.2");
  beast::flat_buffer bo;
  CHECK(get_on(other, bo, "/api/v1/x").result_int() == 200);

  // A place freed on the first address is usable again.
  beast::error_code ec;
  held[0].shutdown(tcp::socket::shutdown_both, ec);
  held[0].close(ec);
  REQUIRE(eventually([&] { return server.open_connections() == 3; }));
  tcp::socket again = from("127.0.0.1");
  beast::flat_buffer ba;
  CHECK(get_on(again, ba, "/api/v1/x").result_int() == 200);
  CHECK(server.network_counters().rejected_connections_per_address == 1);
}

TEST_CASE("a request not complete within read_timeout is cut off, however slowly it trickles", "[limits]") {
  auto o = base_options();
  o.read_timeout = std::chrono::seconds(1);
  HttpServer server(o, ok_handler());
  const auto port = server.start();
  using Clock = std::chrono::steady_clock;

  // One byte every 200 ms: each read completes quickly, so only a deadline on the whole request
  // (not on each read) ends this.
  net::io_context ioc;
  tcp::socket slow = connect_to(ioc, port);
  slow.non_blocking(true);
  const std::string request = "GET /api/v1/x HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Padding: " + std::string(200, 'p');
  const auto start = Clock::now();
  std::optional<Clock::duration> closed_after;
  for (std::size_t i = 0; i < request.size() && Clock::now() - start < std::chrono::seconds(10); ++i) {
    beast::error_code ec;
    slow.write_some(net::buffer(&request[i], 1), ec);
    char byte;
    const std::size_t n = slow.read_some(net::buffer(&byte, 1), ec);
    if (ec != net::error::would_block || n > 0) {  // eof or reset: the server has closed it
      closed_after = Clock::now() - start;
      break;
    }
    // Meanwhile everyone else is served.
    if (i == 1) CHECK(get(port, "/api/v1/x").result_int() == 200);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  REQUIRE(closed_after);
  CHECK(*closed_after >= std::chrono::milliseconds(900));
  CHECK(*closed_after < std::chrono::seconds(4));
  CHECK(server.network_counters().read_timeouts == 1);

  // An idle keep-alive connection (a request answered, then silence) is closed after the same
  // time, without being counted as a timed-out request.
  tcp::socket idle = connect_to(ioc, port);
  beast::flat_buffer buffer;
  CHECK(get_on(idle, buffer, "/api/v1/x").result_int() == 200);
  const auto idle_start = Clock::now();
  char byte;
  beast::error_code ec;
  idle.read_some(net::buffer(&byte, 1), ec);  // blocks until the server closes
  CHECK(ec == net::error::eof);
  CHECK(Clock::now() - idle_start >= std::chrono::milliseconds(900));
  CHECK(server.network_counters().read_timeouts == 1);
  CHECK(get(port, "/api/v1/x").result_int() == 200);
}

TEST_CASE("a 503 busy answer is logged as load shed (warn), another 5xx as a failure (error)", "[limits]") {
  std::mutex mu;
  std::vector<std::string> lines;
  uwbfuse::log::logger().configure(uwbfuse::log::Level::info, uwbfuse::log::Format::text);
  uwbfuse::log::logger().set_sink([&](std::string_view line) {
    std::lock_guard lock(mu);
    lines.emplace_back(line);
  });
  {
    HttpServer server(base_options(), [](const HttpRequest& req) {
      HttpResponse r;
      r.status = req.path.find("busy") != std::string::npos ? 503 : 500;
      r.body = R"({"error":{"code":"busy","message":"retry shortly"}})";
      return r;
    });
    const auto port = server.start();
    CHECK(get(port, "/api/v1/busy").result_int() == 503);
    CHECK(get(port, "/api/v1/broken").result_int() == 500);
  }
  uwbfuse::log::logger().set_sink(nullptr);
  std::lock_guard lock(mu);
  int busy = 0, failed = 0;
  for (const auto& l : lines) {
    INFO(l);
    if (l.find("request_busy") != std::string::npos) {
      ++busy;
      CHECK(l.find(" warn ") != std::string::npos);
    }
    if (l.find("request_failed") != std::string::npos) {
      ++failed;
      CHECK(l.find(" error ") != std::string::npos);
      CHECK(l.find("broken") != std::string::npos);
    }
  }
  CHECK(busy == 1);
  CHECK(failed == 1);
}

