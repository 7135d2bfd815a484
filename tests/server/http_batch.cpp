// The opt-in batched stream (`/api/v1/stream?batch=1`) through a real server: fixes arrive as JSON
// arrays, every one exactly once and in publish order, protocol messages stay objects, and the
// slow-client policy holds as in the default mode.
#include <atomic>
#include <catch2/catch.hpp>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "server/http/http_server.h"
#include "tests/server/http_test_support.h"

using namespace uwbfuse::server::http;
using namespace uwbfuse::server::http::test;

namespace {

std::shared_ptr<const std::string> fix(const std::string& tag, const std::string& source, long seq, std::size_t pad = 0) {
  nlohmann::json j{{"type", "fix"}, {"tag", tag}, {"source", source}, {"seq", seq}};
  if (pad) j["pad"] = std::string(pad, '.');
  return std::make_shared<const std::string>(j.dump());
}

HttpServerOptions options() {
  HttpServerOptions o;
  o.port = 0;
  o.read_timeout = std::chrono::seconds(60);
  return o;
}

constexpr const char* kBatch = "/api/v1/stream?batch=1";

// One frame of a batch client: an array of fix messages; returns their seqs (REQUIREs the shape).
std::vector<long> seqs_of(const std::string& frame, std::vector<std::string>* tags = nullptr) {
  const auto j = nlohmann::json::parse(frame);
  REQUIRE(j.is_array());
  REQUIRE_FALSE(j.empty());
  std::vector<long> out;
  for (const auto& f : j) {
    REQUIRE(f.at("type") == "fix");
    out.push_back(f.at("seq"));
    if (tags) tags->push_back(f.at("tag"));
  }
  return out;
}

}  // namespace

TEST_CASE("?batch=1: the snapshot is one array; protocol messages stay objects", "[batch]") {
  HttpServer server(options(), nullptr);
  const auto port = server.start();
  server.publish("T1", "uwb", fix("T1", "uwb", 1));
  server.publish("T0", "uwb", fix("T0", "uwb", 2));
  server.publish("T0", "uwb", fix("T0", "uwb", 3));
  server.publish("T0", "fused", fix("T0", "fused", 4));
  server.publish("T1", "uwb", fix("T1", "uwb", 5));

  WsClient client(port, kBatch, {});
  auto m = client.read();
  REQUIRE(m);
  // The whole snapshot is queued before the first write, so it leaves as one frame, by tag then source.
  CHECK(seqs_of(*m) == std::vector<long>{4, 3, 5});

  client.write(R"({"type":"subscribe","tags":["T0"]})");
  m = client.read();
  REQUIRE(m);
  const auto ack = nlohmann::json::parse(*m);
  REQUIRE(ack.is_object());
  CHECK(ack.at("type") == "subscribed");
  m = client.read();
  REQUIRE(m);
  CHECK(seqs_of(*m) == std::vector<long>{4, 3});  // the new filter's snapshot; still batched
  server.publish("T1", "uwb", fix("T1", "uwb", 6));  // filtered out
  server.publish("T0", "uwb", fix("T0", "uwb", 7));
  m = client.read();
  REQUIRE(m);
  CHECK(seqs_of(*m) == std::vector<long>{7});
  // Counted when the write completes, which may be just after the client read the frame.
  CHECK(eventually([&] { return server.counters().messages_sent == 3 + 1 + 2 + 1; }));  // every fix in a frame counts
}

TEST_CASE("?batch=1 delivers every fix exactly once, in publish order", "[batch]") {
  HttpServer server(options(), nullptr);
  const auto port = server.start();
  WsClient client(port, kBatch, {});
  REQUIRE(eventually([&] { return server.counters().clients == 1; }));

  constexpr long kFixes = 20000;
  std::vector<long> seen;
  std::atomic<long> count{0};
  long frames = 0;
  std::thread reader([&] {
    while (count.load() < kFixes) {
      auto m = client.read();
      if (!m) break;
      ++frames;
      for (long s : seqs_of(*m)) seen.push_back(s);
      count.store(static_cast<long>(seen.size()));
    }
  });
  const std::vector<std::string> tags{"T0", "T1", "T2"};
  for (long i = 0; i < kFixes; ++i) {
    // Within the queue's room: this is about order and completeness, not overflow.
    REQUIRE(eventually([&] { return i - count.load() < 128; }));
    const auto& tag = tags[static_cast<std::size_t>(i) % tags.size()];
    server.publish(tag, i % 2 ? "uwb" : "fused", fix(tag, i % 2 ? "uwb" : "fused", i));
  }
  reader.join();
  REQUIRE(seen.size() == static_cast<std::size_t>(kFixes));
  for (long i = 0; i < kFixes; ++i) REQUIRE(seen[static_cast<std::size_t>(i)] == i);
  CHECK(frames <= kFixes);
  CHECK(server.counters().dropped == 0);
  CHECK(eventually([&] { return server.counters().messages_sent == static_cast<std::uint64_t>(kFixes); }));
  // The server counted the frames the client read, and the fixes it was given.
  const auto c = server.counters();
  CHECK(c.frames_sent == static_cast<std::uint64_t>(frames));
  CHECK(c.published == static_cast<std::uint64_t>(kFixes));
  CHECK(c.write_wakeups >= 1);
  CHECK(c.write_wakeups <= c.frames_sent);  // a write is scheduled for one or more frames
}

TEST_CASE("?batch=1 keeps the slow-client policy: newest fix of every key, in order, drops counted", "[batch]") {
  HttpServer server(options(), nullptr);
  const auto port = server.start();
  WsClient slow(port, kBatch, {}, 16 * 1024);
  REQUIRE(eventually([&] { return server.counters().clients == 1; }));

  // The client reads nothing while 20000 fixes of three keys are published: its socket backs up,
  // its queue fills and older fixes of a key give way to newer ones.
  constexpr long kFixes = 20000;
  const std::vector<std::string> tags{"T0", "T1", "T2"};
  std::map<std::string, long> newest;
  for (long i = 0; i < kFixes; ++i) {
    const auto& tag = tags[static_cast<std::size_t>(i) % tags.size()];
    server.publish(tag, "fused", fix(tag, "fused", i, 200));
    newest[tag] = i;
  }
  std::map<std::string, long> last;
  long received = 0;
  while (last != newest) {
    auto m = slow.read();
    if (!m) break;
    std::vector<std::string> frame_tags;
    const auto seqs = seqs_of(*m, &frame_tags);
    CHECK(seqs.size() <= options().ws_queue_limit);  // a batch is at most a queue's worth
    for (std::size_t k = 0; k < seqs.size(); ++k) {
      if (last.count(frame_tags[k])) REQUIRE(seqs[k] > last[frame_tags[k]]);
      last[frame_tags[k]] = seqs[k];
      ++received;
    }
  }
  REQUIRE_FALSE(slow.closed());  // three keys always fit the queue: nothing forces a close
  CHECK(last == newest);
  const auto c = server.counters();
  CHECK(received < kFixes);
  CHECK(c.dropped > 0);
  CHECK(c.dropped + static_cast<std::uint64_t>(received) == static_cast<std::uint64_t>(kFixes));
}

TEST_CASE("a bad batch value gets 400 naming the parameter", "[batch]") {
  HttpServer server(options(), nullptr);
  const auto port = server.start();
  for (const char* target : {"/api/v1/stream?batch=yes", "/api/v1/stream?batch=", "/api/v1/stream?tags=T0&batch=2"}) {
    INFO(target);
    WsClient c{WsClient::Unconnected{}};
    const auto r = c.try_handshake(port, target, {});
    CHECK(r.result_int() == 400);
    const auto j = nlohmann::json::parse(r.body());
    CHECK(j.at("error").at("message").get<std::string>().find("(parameter: batch)") != std::string::npos);
  }
  CHECK(server.counters().clients == 0);

  WsClient plain(port, "/api/v1/stream?batch=0", {});  // the default, spelled out: one object per fix
  REQUIRE(eventually([&] { return server.counters().clients == 1; }));
  server.publish("T0", "uwb", fix("T0", "uwb", 1));
  const auto m = plain.read();
  REQUIRE(m);
  const auto j = nlohmann::json::parse(*m);
  CHECK(j.is_object());
  CHECK(j.at("seq") == 1);
}
