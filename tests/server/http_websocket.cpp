// The live stream through a real server: snapshot, order, slow clients, shutdown.
#include <atomic>
#include <boost/asio/read.hpp>
#include <boost/asio/read_until.hpp>
#include <catch2/catch.hpp>
#include <map>
#include <nlohmann/json.hpp>

#include "server/http/http_server.h"
#include "tests/server/http_test_support.h"

using namespace uwbfuse::server::http;
using namespace uwbfuse::server::http::test;

namespace {

// A fix-like message; `pad` bytes of filler make a slow client's buffers fill sooner.
std::shared_ptr<const std::string> fix(const std::string& tag, const std::string& source, long seq, std::size_t pad = 0) {
  nlohmann::json j{{"type", "fix"}, {"tag", tag}, {"source", source}, {"seq", seq}};
  if (pad) j["pad"] = std::string(pad, '.');
  return std::make_shared<const std::string>(j.dump());
}

struct Seen {
  std::string tag, source;
  long seq;
};
Seen parse(const std::string& text) {
  const auto j = nlohmann::json::parse(text);
  return {j.at("tag"), j.at("source"), j.at("seq")};
}

HttpServerOptions options() {
  HttpServerOptions o;
  o.port = 0;
  o.read_timeout = std::chrono::seconds(60);
  return o;
}

// Reads in its own thread until `expected` messages arrived or the stream closed.
struct Reader {
  WsClient& client;
  std::vector<std::string> messages;
  std::atomic<long> count{0};
  std::thread thread;

  Reader(WsClient& c, long expected) : client(c) {
    thread = std::thread([this, expected] {
      while (count.load() < expected) {
        auto m = client.read();
        if (!m) break;
        messages.push_back(std::move(*m));
        count.fetch_add(1);
      }
    });
  }
  ~Reader() {
    if (thread.joinable()) thread.join();
  }
  void join() { thread.join(); }
};

}  // namespace

TEST_CASE("a new client first gets the latest message of every tag and source", "[http][websocket]") {
  HttpServer server(options(), nullptr);
  const auto port = server.start();
  server.publish("T1", "uwb", fix("T1", "uwb", 1));
  server.publish("T0", "uwb", fix("T0", "uwb", 2));
  server.publish("T0", "uwb", fix("T0", "uwb", 3));
  server.publish("T0", "fused", fix("T0", "fused", 4));
  server.publish("T1", "uwb", fix("T1", "uwb", 5));

  WsClient client(port);
  std::vector<long> snapshot;
  for (int i = 0; i < 3; ++i) {
    auto m = client.read();
    REQUIRE(m);
    snapshot.push_back(parse(*m).seq);
  }
  // Ordered by tag, then source: T0/fused, T0/uwb, T1/uwb.
  CHECK(snapshot == std::vector<long>{4, 3, 5});

  REQUIRE(eventually([&] { return server.counters().clients == 1; }));
  server.publish("T2", "fused", fix("T2", "fused", 6));
  auto next = client.read();
  REQUIRE(next);
  CHECK(parse(*next).seq == 6);
  CHECK(parse(*next).tag == "T2");
}

namespace {

// The first WebSocket frame header the server sends after a raw upgrade to `target`: the header's
// first byte (FIN and opcode) and the payload length. Raw because Beast's client joins fragments
// before a test could see them.
std::pair<unsigned, std::uint64_t> first_frame_header(std::uint16_t port, const std::string& target) {
  net::io_context ioc;
  tcp::socket s(ioc);
  s.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
  const std::string upgrade = "GET " + target +
                              " HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                              "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n";
  net::write(s, net::buffer(upgrade));
  std::string in;
  const std::size_t head = net::read_until(s, net::dynamic_buffer(in), "\r\n\r\n");
  REQUIRE(in.rfind("HTTP/1.1 101", 0) == 0);
  in.erase(0, head);
  auto need = [&](std::size_t n) {
    if (in.size() < n) {
      const std::size_t have = in.size();
      in.resize(n);
      net::read(s, net::buffer(&in[have], n - have));
    }
  };
  need(2);
  const auto b0 = static_cast<unsigned char>(in[0]), len7 = static_cast<unsigned char>(in[1] & 0x7f);
  std::uint64_t len = len7;
  const std::size_t extra = len7 == 126 ? 2 : len7 == 127 ? 8 : 0;
  need(2 + extra);
  if (extra) {
    len = 0;
    for (std::size_t i = 0; i < extra; ++i) len = (len << 8) | static_cast<unsigned char>(in[2 + i]);
  }
  return {b0, len};
}

}  // namespace

TEST_CASE("a message larger than 4 KiB leaves as one frame, not Beast's 4 KiB fragments", "[http][websocket]") {
  HttpServer server(options(), nullptr);
  const auto port = server.start();
  const auto big = fix("T0", "uwb", 1, 10000);
  server.publish("T0", "uwb", big);
  for (const std::string target : {"/api/v1/stream", "/api/v1/stream?batch=1"}) {
    INFO(target);
    const auto [b0, len] = first_frame_header(port, target);
    CHECK(b0 == 0x81);  // FIN set, opcode text: the whole message in this frame
    CHECK(len == big->size() + (target.find("batch") != std::string::npos ? 2 : 0));  // [ ] around a batch
  }
}

TEST_CASE("published messages arrive complete and in order", "[http][websocket]") {
  HttpServer server(options(), nullptr);
  const auto port = server.start();
  WsClient client(port);
  REQUIRE(eventually([&] { return server.counters().clients == 1; }));

  constexpr long kMessages = 20000;
  const std::vector<std::string> tags{"T0", "T1", "T2"};
  Reader reader(client, kMessages);
  for (long i = 0; i < kMessages; ++i) {
    // Stay within the client's queue: this test is about order, not overflow.
    REQUIRE(eventually([&] { return i - reader.count.load() < 128; }));
    const auto& tag = tags[static_cast<std::size_t>(i) % tags.size()];
    server.publish(tag, i % 2 ? "uwb" : "fused", fix(tag, i % 2 ? "uwb" : "fused", i));
  }
  reader.join();
  REQUIRE(reader.messages.size() == static_cast<std::size_t>(kMessages));
  for (long i = 0; i < kMessages; ++i) REQUIRE(parse(reader.messages[static_cast<std::size_t>(i)]).seq == i);
  CHECK(server.counters().dropped == 0);
  // Counted when the write completes, which may be just after the client read the last frame.
  CHECK(eventually([&] { return server.counters().messages_sent == static_cast<std::uint64_t>(kMessages); }));
  const auto c = server.counters();
  CHECK(c.frames_sent == c.messages_sent);  // one message per frame without ?batch=1
  CHECK(c.published == static_cast<std::uint64_t>(kMessages));
  CHECK(c.write_wakeups >= 1);
  CHECK(c.write_wakeups <= c.frames_sent);
}

TEST_CASE("a client that never reads costs nobody else anything", "[http][websocket]") {
  HttpServer server(options(), nullptr);
  const auto port = server.start();
  WsClient slow(port, 16 * 1024);
  WsClient normal(port);
  REQUIRE(eventually([&] { return server.counters().clients == 2; }));

  constexpr long kMessages = 100000;
  const std::vector<std::string> tags{"T0", "T1", "T2"};
  std::map<std::string, long> newest;
  Reader reader(normal, kMessages);
  long published = 0;
  for (long i = 0; i < kMessages; ++i) {
    // Paced by the normal client only; the slow one reads nothing the whole time.
    REQUIRE(eventually([&] { return i - reader.count.load() < 128; }));
    const auto& tag = tags[static_cast<std::size_t>(i) % tags.size()];
    server.publish(tag, "fused", fix(tag, "fused", i, 200));
    newest[tag] = i;
    ++published;
  }
  CHECK(published == kMessages);  // every publish returned

  reader.join();
  REQUIRE(reader.messages.size() == static_cast<std::size_t>(kMessages));
  for (long i = 0; i < kMessages; ++i) REQUIRE(parse(reader.messages[static_cast<std::size_t>(i)]).seq == i);

  // The slow client now reads what it was left: its keys' messages in order, ending with the
  // newest of each -- or a close frame saying it was too slow.
  std::map<std::string, long> last;
  long received = 0;
  while (last != newest) {
    auto m = slow.read();
    if (!m) break;
    ++received;
    const Seen s = parse(*m);
    if (last.count(s.tag)) REQUIRE(s.seq > last[s.tag]);
    last[s.tag] = s.seq;
  }
  if (slow.closed()) {
    CHECK((slow.close_code() == 1008 || slow.close_code() == 1013));
    CHECK(server.counters().closed_slow == 1);
  } else {
    CHECK(last == newest);
    CHECK(received < kMessages);  // it cannot have had room for everything
  }
  const auto c = server.counters();
  CHECK(c.dropped > 0);
  CHECK(c.dropped + static_cast<std::uint64_t>(received) <= static_cast<std::uint64_t>(kMessages) + 256);
}

TEST_CASE("a slow client with more keys than queue room is closed with 1008", "[http][websocket]") {
  HttpServerOptions o = options();
  o.ws_queue_limit = 4;
  HttpServer server(o, nullptr);
  const auto port = server.start();
  WsClient slow(port, 16 * 1024);
  REQUIRE(eventually([&] { return server.counters().clients == 1; }));

  // Eight keys round robin: once the socket backs up, four distinct keys fill the queue and the
  // fifth has nothing it may replace.
  const std::vector<std::string> tags{"T0", "T1", "T2", "T3", "T4", "T5", "T6", "T7"};
  std::vector<std::shared_ptr<const std::string>> payloads;
  for (std::size_t k = 0; k < tags.size(); ++k) payloads.push_back(fix(tags[k], "uwb", static_cast<long>(k), 2048));
  for (std::size_t i = 0; i < 20000 && server.counters().closed_slow == 0; ++i)
    server.publish(tags[i % tags.size()], "uwb", payloads[i % tags.size()]);
  REQUIRE(eventually([&] { return server.counters().closed_slow == 1; }));

  while (slow.read()) {
  }
  CHECK(slow.close_code() == 1008);
  REQUIRE(eventually([&] { return server.counters().clients == 0; }));
}

TEST_CASE("a client message over the read limit closes that client", "[http][websocket]") {
  HttpServer server(options(), nullptr);
  const auto port = server.start();
  WsClient client(port);
  REQUIRE(eventually([&] { return server.counters().clients == 1; }));
  client.write("hello");  // small messages are ignored
  client.write(std::string(8192, 'x'));
  while (client.read()) {
  }
  CHECK(client.close_code() == 1009);  // message too big
}

TEST_CASE("stop() closes clients with 1001 and later publishes are ignored", "[http][websocket]") {
  HttpServer server(options(), nullptr);
  const auto port = server.start();
  WsClient a(port);
  WsClient b(port);
  REQUIRE(eventually([&] { return server.counters().clients == 2; }));
  server.publish("T0", "fused", fix("T0", "fused", 1));
  Reader ra(a, 1000);
  Reader rb(b, 1000);
  server.stop();
  ra.join();
  rb.join();
  CHECK(a.closed());
  CHECK(b.closed());
  CHECK(a.close_code() == 1001);
  CHECK(b.close_code() == 1001);
  CHECK(ra.messages.size() == 1);
  const auto sent = server.counters().messages_sent;
  server.publish("T0", "fused", fix("T0", "fused", 2));
  CHECK(server.counters().messages_sent == sent);
  server.stop();  // idempotent
  CHECK(server.open_connections() == 0);
}
