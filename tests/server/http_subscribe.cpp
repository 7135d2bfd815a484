// Subscriptions by tag and source (query and subscribe message), their validation, and keepalive:
// through a real server with Beast WebSocket clients.
#include <atomic>
#include <memory>
#include <vector>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "server/http/http_server.h"
#include "server/http/stream_filter.h"
#include "tests/server/http_test_support.h"

using namespace uwbfuse::server;
using namespace uwbfuse::server::http;
using namespace uwbfuse::server::http::test;

namespace {

std::shared_ptr<const std::string> fix(const std::string& tag, const std::string& source, long seq) {
  return std::make_shared<const std::string>(
      nlohmann::json{{"type", "fix"}, {"tag", tag}, {"source", source}, {"seq", seq}}.dump());
}

HttpServerOptions options() {
  HttpServerOptions o;
  o.port = 0;
  return o;
}

void publish_grid(HttpServer& server, long seq) {
  for (const char* tag : {"T0", "T1", "T2"})
    for (const char* source : {"uwb", "fused"}) server.publish(tag, source, fix(tag, source, seq));
}

// Reads until a fix with seq == `last` arrives; returns every fix message's (tag, source, seq).
std::vector<std::tuple<std::string, std::string, long>> read_fixes_until(WsClient& c, long last, int max_messages = 100) {
  std::vector<std::tuple<std::string, std::string, long>> out;
  for (int i = 0; i < max_messages; ++i) {
    const auto m = c.read();
    REQUIRE(m);
    const auto j = nlohmann::json::parse(*m);
    if (j.at("type") != "fix") continue;
    out.emplace_back(j.at("tag"), j.at("source"), j.at("seq"));
    if (j.at("seq") == last) return out;
  }
  FAIL("no fix with seq " << last);
  return out;
}

std::vector<std::tuple<std::string, std::string, long>> read_fixes(WsClient& c, int n) {
  std::vector<std::tuple<std::string, std::string, long>> out;
  while (static_cast<int>(out.size()) < n) {
    const auto m = c.read();
    REQUIRE(m);
    const auto j = nlohmann::json::parse(*m);
    REQUIRE(j.at("type") == "fix");
    out.emplace_back(j.at("tag"), j.at("source"), j.at("seq"));
  }
  return out;
}

nlohmann::json read_json(WsClient& c) {
  const auto m = c.read();
  REQUIRE(m);
  return nlohmann::json::parse(*m);
}

}  // namespace

TEST_CASE("?tags= and ?sources= select what a client gets, snapshot included", "[subscribe]") {
  HttpServer server(options(), nullptr);
  const auto port = server.start();
  publish_grid(server, 1);  // the snapshot: 6 keys

  WsClient both(port, "/api/v1/stream?tags=T0,T2&sources=fused", {});
  WsClient tags_only(port, "/api/v1/stream?tags=T1", {});
  WsClient all(port);
  REQUIRE(eventually([&] { return server.counters().clients == 3; }));
  publish_grid(server, 2);
  server.publish("T1", "fused", fix("T1", "fused", 3));  // the end marker for tags_only
  server.publish("T2", "fused", fix("T2", "fused", 3));  // ... and for `both`

  using F = std::tuple<std::string, std::string, long>;
  CHECK(read_fixes_until(both, 3) ==
        std::vector<F>{{"T0", "fused", 1}, {"T2", "fused", 1}, {"T0", "fused", 2}, {"T2", "fused", 2}, {"T2", "fused", 3}});
  CHECK(read_fixes_until(tags_only, 3) == std::vector<F>{{"T1", "fused", 1}, {"T1", "uwb", 1}, {"T1", "uwb", 2},
                                                         {"T1", "fused", 2}, {"T1", "fused", 3}});
  CHECK(read_fixes_until(all, 3).size() == 6 + 6 + 1);
}

TEST_CASE("a bad subscription in the query gets 400 naming the parameter", "[subscribe]") {
  HttpServer server(options(), nullptr);
  const auto port = server.start();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"/api/v1/stream?sources=imu", "sources"},
      {"/api/v1/stream?tags=", "tags"},
      {"/api/v1/stream?tags=T0,,T1", "tags"},
      {"/api/v1/stream?tags=T0%27%20OR%201%3D1", "tags"},
      {"/api/v1/stream?tags=T0&tags=T1", "tags"},
      {"/api/v1/stream?tag=T0", "tag"},
      {"/api/v1/stream?tags=" + std::string(65, 'x'), "tags"},
  };
  for (const auto& [target, parameter] : cases) {
    INFO(target);
    WsClient c{WsClient::Unconnected{}};
    const auto r = c.try_handshake(port, target, {});
    CHECK(r.result_int() == 400);
    const auto j = nlohmann::json::parse(r.body());
    CHECK(j.at("error").at("code") == "bad_parameter");
    CHECK(j.at("error").at("message").get<std::string>().find("(parameter: " + parameter + ")") != std::string::npos);
  }
  CHECK(server.counters().clients == 0);
}

TEST_CASE("a subscribe message switches the filter, is acknowledged, and brings its snapshot", "[subscribe]") {
  HttpServer server(options(), nullptr);
  const auto port = server.start();
  publish_grid(server, 1);
  WsClient c(port, "/api/v1/stream?tags=T0", {});
  using F = std::tuple<std::string, std::string, long>;
  CHECK(read_fixes(c, 2) == std::vector<F>{{"T0", "fused", 1}, {"T0", "uwb", 1}});

  c.write(R"({"type":"subscribe","tags":["T1"],"sources":["uwb"]})");
  const auto ack = read_json(c);
  CHECK(ack.at("type") == "subscribed");
  CHECK(ack.at("tags") == nlohmann::json::array({"T1"}));
  CHECK(ack.at("sources") == nlohmann::json::array({"uwb"}));
  CHECK(read_fixes_until(c, 1, 1) == std::vector<F>{{"T1", "uwb", 1}});  // the snapshot of the new filter
  publish_grid(server, 2);
  server.publish("T1", "uwb", fix("T1", "uwb", 3));
  CHECK(read_fixes_until(c, 3) == std::vector<F>{{"T1", "uwb", 2}, {"T1", "uwb", 3}});

  // Empty lists (or leaving them out) mean everything again.
  c.write(R"({"type":"subscribe"})");
  CHECK(read_json(c).at("tags").empty());
  const auto snapshot = read_fixes(c, 6);  // all six keys, by tag then source
  CHECK(std::get<0>(snapshot.front()) == "T0");
  CHECK(snapshot[3] == F{"T1", "uwb", 3});
  CHECK(std::get<0>(snapshot.back()) == "T2");
}

TEST_CASE("a bad subscribe message gets an error message and changes nothing", "[subscribe]") {
  HttpServer server(options(), nullptr);
  const auto port = server.start();
  WsClient c(port, "/api/v1/stream?tags=T0", {});
  REQUIRE(eventually([&] { return server.counters().clients == 1; }));
  for (const char* bad : {"not json", R"([1,2])", R"({"type":"unsubscribe"})", R"({"type":"subscribe","tags":"T0"})",
                          R"({"type":"subscribe","tags":[7]})", R"({"type":"subscribe","sources":["imu"]})",
                          R"({"type":"subscribe","colour":["red"]})"}) {
    INFO(bad);
    c.write(bad);
    const auto j = read_json(c);
    CHECK(j.at("type") == "error");
    CHECK(j.at("error").at("code") == "bad_subscription");
    CHECK_FALSE(j.at("error").at("message").get<std::string>().empty());
  }
  server.publish("T1", "fused", fix("T1", "fused", 1));
  server.publish("T0", "fused", fix("T0", "fused", 2));
  CHECK(read_json(c).at("tag") == "T0");  // still subscribed to T0 only
  CHECK(server.counters().clients == 1);
}

TEST_CASE("StreamFilter matching and message parsing", "[subscribe]") {
  FilterError e;
  auto f = filter_from_message(R"({"type":"subscribe","tags":["T0","T0","T1"],"sources":["fused"]})", e);
  REQUIRE(f);
  CHECK(f->tags == std::vector<std::string>{"T0", "T1"});  // duplicates collapse
  CHECK(f->matches("T1", "fused"));
  CHECK_FALSE(f->matches("T1", "uwb"));
  CHECK_FALSE(f->matches("T2", "fused"));
  CHECK(StreamFilter{}.matches("anything", "uwb"));
  nlohmann::json many{{"type", "subscribe"}, {"tags", nlohmann::json::array()}};
  for (int i = 0; i < 257; ++i) {
    std::string tag = "T";  // not "T" + to_string(i): GCC 12's false -Wrestrict (PR 105651)
    tag += std::to_string(i);
    many["tags"].push_back(tag);
  }
  CHECK_FALSE(filter_from_message(many.dump(), e));
  CHECK(e.parameter == "tags");
}

TEST_CASE("keepalive: a silent but live client stays; one that answers no ping is closed", "[subscribe]") {
  auto o = options();
  o.ws_idle_timeout = std::chrono::seconds(2);  // ping after 1 s of silence, drop after 2 s
  HttpServer server(o, nullptr);
  const auto port = server.start();

  // Reading answers the server's pings (Beast replies with a pong inside read()).
  WsClient live(port);
  std::atomic<bool> live_closed{false};
  std::thread reader([&] {
    while (live.read()) {
    }
    live_closed = true;
  });
  // This one never reads, so it never answers a ping.
  WsClient deaf(port);
  REQUIRE(eventually([&] { return server.counters().clients == 2; }));

  // Nothing is published: only pings keep `live` open. 5 s is 2.5 idle timeouts.
  REQUIRE(eventually([&] { return server.counters().clients == 1; }, std::chrono::seconds(10)));
  std::this_thread::sleep_for(std::chrono::seconds(3));
  CHECK(server.counters().clients == 1);
  CHECK_FALSE(live_closed.load());
  server.publish("T0", "fused", fix("T0", "fused", 1));  // and it still gets fixes
  REQUIRE(eventually([&] { return server.counters().messages_sent == 1; }));
  server.stop();
  reader.join();
  CHECK(live.close_code() == 1001);
}

TEST_CASE("with 4 io threads every subscribed client gets exactly its messages, in order", "[subscribe]") {
  auto o = options();
  o.threads = 4;
  HttpServer server(o, nullptr);
  const auto port = server.start();
  constexpr int kClients = 8;
  constexpr long kMessages = 4000;
  const std::vector<std::string> tags{"T0", "T1", "T2", "T3"};
  const auto tag_of = [&](long seq) { return tags[static_cast<std::size_t>(seq % 4)]; };
  const auto source_of = [](long seq) { return std::string((seq / 4) % 2 ? "uwb" : "fused"); };
  // Client i subscribes to tag i % 4; the odd ones to fused fixes only.
  const auto wants = [&](int i, long seq) {
    return tag_of(seq) == tags[static_cast<std::size_t>(i % 4)] && (i % 2 == 0 || source_of(seq) == "fused");
  };
  std::vector<std::unique_ptr<WsClient>> clients;
  std::vector<std::vector<long>> expected(kClients), seqs(kClients);
  for (int i = 0; i < kClients; ++i) {
    clients.push_back(std::make_unique<WsClient>(
        port, "/api/v1/stream?tags=" + tags[static_cast<std::size_t>(i % 4)] + (i % 2 ? "&sources=fused" : ""), Headers{}));
    for (long seq = 0; seq < kMessages; ++seq)
      if (wants(i, seq)) expected[i].push_back(seq);
  }
  REQUIRE(eventually([&] { return server.counters().clients == kClients; }));

  std::vector<std::atomic<long>> got(kClients);
  std::vector<std::thread> readers;
  for (int i = 0; i < kClients; ++i)
    readers.emplace_back([&, i] {
      while (seqs[i].size() < expected[i].size()) {
        const auto m = clients[i]->read();
        if (!m) return;
        seqs[i].push_back(nlohmann::json::parse(*m).at("seq").get<long>());
        ++got[i];
      }
    });
  std::vector<long> offered(kClients, 0);
  bool stalled = false;
  for (long seq = 0; seq < kMessages && !stalled; ++seq) {
    for (int i = 0; i < kClients && !stalled; ++i) {
      if (!wants(i, seq)) continue;
      // Stay within every client's queue: this test is about threads and order, not overflow.
      stalled = !eventually([&] { return offered[i] - got[i].load() < 128; });
      ++offered[i];
    }
    server.publish(tag_of(seq), source_of(seq), fix(tag_of(seq), source_of(seq), seq));
  }
  if (stalled) server.stop();  // closes every client, so the readers return
  for (auto& r : readers) r.join();
  CHECK_FALSE(stalled);
  for (int i = 0; i < kClients; ++i) {
    INFO("client " << i);
    CHECK(seqs[i] == expected[i]);
  }
  CHECK(server.counters().dropped == 0);
}
