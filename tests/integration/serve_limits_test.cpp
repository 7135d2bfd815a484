// `uwbfuse serve` with the network limit and log flags set small: each limit answers with its
// status (431, 413, 1009, 429 with Retry-After), /metrics counts them, the JSON log lines parse,
// and out-of-range flag values are usage errors. The real binary on loopback, a temporary database.
#include <sys/wait.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "server_process.h"

using namespace std::chrono_literals;
using uwbfuse::test::ServerProcess;
using TempDir = uwbfuse::test::TempDir;
using uwbfuse::test::with_stderr;

namespace {

namespace fs = std::filesystem;
namespace net = boost::asio;
namespace beast = boost::beast;
namespace bh = beast::http;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;

bh::response<bh::string_body> raw(int port, const std::string& bytes) {
  net::io_context ioc;
  tcp::socket s(ioc);
  s.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
  net::write(s, net::buffer(bytes));
  beast::flat_buffer buffer;
  bh::response<bh::string_body> res;
  bh::read(s, buffer, res);
  return res;
}

std::string message_of(const bh::response<bh::string_body>& r) {
  INFO(r.body());
  return nlohmann::json::parse(r.body()).at("error").at("message");
}

}  // namespace

TEST_CASE("serve: every network limit flag takes effect and is answered with its status") {
  TempDir tmp("uwbfuse-limits");
  ServerProcess server("/bin/sh", with_stderr(UWBFUSE_BIN, {"serve", "--listen", "127.0.0.1:0", "--db", (tmp.path / "t.db").string(),
                                             "--sim", "paper", "--max-header-bytes", "2048", "--max-body-bytes", "100",
                                             "--ws-max-message-bytes", "128", "--rate-limit", "1", "--rate-burst", "5",
                                             "--read-timeout", "5", "--ws-idle-timeout", "5", "--rest-workers", "1",
                                             "--io-threads", "2",
                                             "--log-format", "json", "--log-level", "info"}));
  const auto listening = server.wait_for("listening on http://127.0.0.1:", 20s);
  INFO(server.output());
  REQUIRE(listening);
  const int port = uwbfuse::test::port_from_listening_line(*listening);

  // Headers over 2048 bytes: 431, and the message names the flag.
  const auto big_header = raw(port, "GET /api/v1/health HTTP/1.1\r\nHost: x\r\nX-Pad: " + std::string(3000, 'a') + "\r\n\r\n");
  CHECK(big_header.result_int() == 431);
  CHECK(message_of(big_header).find("2048 bytes (--max-header-bytes)") != std::string::npos);
  CHECK(raw(port, "GET /api/v1/health HTTP/1.1\r\nHost: x\r\nX-Pad: " + std::string(1500, 'a') + "\r\n\r\n").result_int() == 200);

  // A body over 100 bytes: 413 before any handler (no token was needed to find out).
  const std::string body(200, ' ');
  const auto big_body = raw(port, "POST /api/v1/reference-points HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                                  "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body);
  CHECK(big_body.result_int() == 413);
  CHECK(message_of(big_body).find("100 bytes (--max-body-bytes)") != std::string::npos);

  // A WebSocket message over 128 bytes closes that client with 1009.
  {
    net::io_context ioc;
    websocket::stream<tcp::socket> ws(ioc);
    ws.next_layer().connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
    ws.handshake("127.0.0.1", "/api/v1/stream");
    ws.write(net::buffer(std::string(200, 'x')));
    beast::flat_buffer b;
    beast::error_code ec;
    while (!ec) {
      b.consume(b.size());
      ws.read(b, ec);
    }
    CHECK(ws.reason().code == 1009);
  }

  // 1 request/s with a burst of 5: a quick run of 30 gets 429 with Retry-After, then recovers.
  int limited = 0;
  std::string retry_after;
  for (int i = 0; i < 30; ++i) {
    const auto r = raw(port, "GET /api/v1/health HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
    if (r.result_int() == 429) {
      ++limited;
      retry_after = std::string(r[bh::field::retry_after]);
    } else {
      CHECK(r.result_int() == 200);
    }
  }
  CHECK(limited >= 15);
  REQUIRE(!retry_after.empty());
  CHECK(std::stoi(retry_after) >= 1);
  std::this_thread::sleep_for(std::chrono::seconds(std::stoi(retry_after)) + 100ms);

  // /metrics counted each refusal.
  const auto metrics = raw(port, "GET /metrics HTTP/1.1\r\nHost: x\r\n\r\n");
  REQUIRE(metrics.result_int() == 200);
  const std::string& m = metrics.body();
  CHECK(m.find("uwbfuse_http_bad_requests_total 2") != std::string::npos);
  CHECK(m.find("uwbfuse_http_rate_limited_total " + std::to_string(limited)) != std::string::npos);

  server.signal(SIGTERM);
  const auto code = server.wait(20s);
  REQUIRE(code);
  CHECK(*code == 0);

  // The log: JSON lines at info and above, each with ts, level, event.
  std::istringstream lines(server.output());
  std::string line;
  int json_lines = 0, rate_lines = 0, bad_request_lines = 0;
  while (std::getline(lines, line)) {
    if (line.empty() || line.front() != '{') continue;
    const auto j = nlohmann::json::parse(line);
    ++json_lines;
    CHECK(j.contains("ts"));
    CHECK(j.at("level") != "debug");
    if (j.at("event") == "rate_limited") {
      ++rate_lines;
      CHECK(j.at("level") == "warn");
    }
    if (j.at("event") == "bad_request") ++bad_request_lines;
  }
  CHECK(rate_lines >= 1);
  CHECK(bad_request_lines == 2);
  CHECK(json_lines >= 3);
}

TEST_CASE("serve: out-of-range limit and log flags are usage errors naming the flag") {
  TempDir tmp("uwbfuse-limits");
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--max-body-bytes", "0"}, "--max-body-bytes: must be 1.."},
      {{"--max-header-bytes", "10"}, "--max-header-bytes: must be 1024.."},
      {{"--read-timeout", "abc"}, "--read-timeout: expected a whole number"},
      {{"--rest-workers", "0"}, "--rest-workers: must be 1..64 threads"},
      {{"--max-connections-per-address", "0"}, "--max-connections-per-address: must be 1..100000 connections"},
      {{"--io-threads", "65"}, "--io-threads: must be 1..64 threads"},
      {{"--rate-limit", "-1"}, "--rate-limit: expected a number"},
      {{"--log-level", "verbose"}, "--log-level: one of debug, info, warn, error, off"},
      {{"--log-format", "xml"}, "--log-format: text or json"},
  };
  for (const auto& [flags, expected] : cases) {
    std::vector<std::string> args{"serve", "--listen", "127.0.0.1:0", "--db", (tmp.path / "t.db").string()};
    args.insert(args.end(), flags.begin(), flags.end());
    ServerProcess p("/bin/sh", with_stderr(UWBFUSE_BIN, args));
    const auto code = p.wait(20s);
    INFO(p.output());
    REQUIRE(code);
    CHECK(*code == 2);
    CHECK(p.output().find(expected) != std::string::npos);
  }
}

namespace {

// A live configuration (one source reading an empty file, so the server runs without devices)
// with `http` as its "http" field.
fs::path write_config(const fs::path& dir, const std::string& http) {
  const fs::path file = dir / "site.json";
  std::ofstream(file) << R"({"sources":[{"parser":"trek1000","transport":"file:/dev/null"}],"http":)" << http << "}";
  return file;
}

}  // namespace

TEST_CASE("serve --config: the file's \"http\" limits are enforced, and a flag wins over the file") {
  TempDir tmp("uwbfuse-limits");
  const fs::path config = write_config(tmp.path, R"({"max_header_bytes": 2048, "max_body_bytes": 100,
      "rate_limit": 1, "rate_burst": 8, "log_format": "json", "rest_workers": 1})");
  ServerProcess server("/bin/sh", with_stderr(UWBFUSE_BIN, {"serve", "--config", config.string(), "--listen", "127.0.0.1:0", "--db",
                                             (tmp.path / "t.db").string(), "--max-body-bytes", "1000"}));
  const auto listening = server.wait_for("listening on http://127.0.0.1:", 20s);
  INFO(server.output());
  REQUIRE(listening);
  const int port = uwbfuse::test::port_from_listening_line(*listening);

  // max_header_bytes 2048 from the file: 431.
  const auto big_header = raw(port, "GET /api/v1/health HTTP/1.1\r\nHost: x\r\nX-Pad: " + std::string(3000, 'a') + "\r\n\r\n");
  CHECK(big_header.result_int() == 431);
  CHECK(message_of(big_header).find("2048 bytes") != std::string::npos);
  // The file's max_body_bytes 100 is overridden by --max-body-bytes 1000: 200 bytes reach the
  // handler (401, no admin token) instead of 413.
  const std::string body(200, ' ');
  const auto post = raw(port, "POST /api/v1/reference-points HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                              "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body);
  CHECK(post.result_int() == 401);

  // rate_limit 1/s with a burst of 8: a quick run of 30 gets 429s.
  int limited = 0;
  for (int i = 0; i < 30; ++i)
    if (raw(port, "GET /api/v1/health HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n").result_int() == 429) ++limited;
  CHECK(limited >= 18);

  server.signal(SIGTERM);
  REQUIRE(server.wait(20s));
  // log_format "json" from the file: the log lines are JSON objects.
  CHECK(server.output().find("{\"ts\":") != std::string::npos);
}

TEST_CASE("serve --config: a bad or unknown \"http\" field exits 2 and names the field") {
  TempDir tmp("uwbfuse-limits");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"max_header_bytes": 10})", "http.max_header_bytes: must be from 1024 to 1048576, got 10"},
      {R"({"read_timeout_s": "30"})", "http.read_timeout_s: expected a whole number"},
      {R"({"rate_limit": -1})", "http.rate_limit: must be from 0 to"},
      {R"({"log_level": "verbose"})", "http.log_level: one of debug, info, warn, error, off"},
      {R"({"require_read_token": 1})", "http.require_read_token: expected true or false"},
      {R"({"allow_origin": "https://a.example"})", "http.allow_origin: expected an array"},
      {R"({"max_header": 4096})", "http.max_header: unknown field"},
      {R"({"tls_cert": ""})", "http.tls_cert: expected a file name (PEM)"},
      // Relative to the configuration file's folder, and named in the error.
      {R"({"tls_cert": "no-cert.pem", "tls_key": "no-key.pem"})",
       "cannot read the TLS certificate " + (tmp.path / "no-cert.pem").string()},
  };
  for (const auto& [http, expected] : cases) {
    const fs::path config = write_config(tmp.path, http);
    ServerProcess p("/bin/sh", with_stderr(UWBFUSE_BIN, {"serve", "--config", config.string(), "--listen", "127.0.0.1:0", "--db",
                                          (tmp.path / "t.db").string()}));
    const auto code = p.wait(20s);
    INFO(http << "\n" << p.output());
    REQUIRE(code);
    CHECK(*code == 2);
    CHECK(p.output().find(expected) != std::string::npos);
  }
}
