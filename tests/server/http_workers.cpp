// REST handlers run on the worker pool: a slow one (a big streamed export) does not stall the
// WebSocket stream or other requests on the same io thread, and a full queue gets 503.
#include <atomic>
#include <catch2/catch.hpp>
#include <condition_variable>
#include <future>
#include <mutex>
#include <nlohmann/json.hpp>

#include "server/http/http_server.h"
#include "server/http/rest_workers.h"
#include "tests/server/http_test_support.h"

using namespace uwbfuse::server;
using namespace uwbfuse::server::http;
using namespace uwbfuse::server::http::test;

namespace {

// A latch the test opens: handlers wait on it, so "slow" is as long as the test says.
struct Gate {
  std::mutex m;
  std::condition_variable cv;
  bool open = false;
  std::atomic<int> waiting{0};
  void wait() {
    std::unique_lock lock(m);
    ++waiting;
    cv.wait(lock, [this] { return open; });
  }
  void release() {
    {
      std::lock_guard lock(m);
      open = true;
    }
    cv.notify_all();
  }
};

HttpServerOptions one_io_thread() {
  HttpServerOptions o;
  o.port = 0;
  o.threads = 1;  // every connection shares one io thread: a handler on it would stall them all
  o.rest_workers = 2;
  return o;
}

}  // namespace

TEST_CASE("while a slow streamed export runs, WebSocket fixes and other requests keep flowing", "[workers]") {
  Gate gate;
  std::atomic<long> rows_sent{0};
  RestHandler handler = [&](const HttpRequest& req) {
    HttpResponse r;
    if (req.path == "/api/v1/fixes.csv") {
      r.content_type = "text/csv";
      r.body = "seq\r\n";
      // The first chunk is slow (a query waiting on the database), the rest are many rows.
      r.next_chunk = [&, calls = 0](std::string& out) mutable {
        if (calls == 0) gate.wait();
        if (++calls > 200) return false;
        for (int i = 0; i < 1000; ++i) out += std::to_string(rows_sent++) + "\r\n";
        return true;
      };
      return r;
    }
    r.body = R"({"ok":true})";
    return r;
  };
  HttpServer server(one_io_thread(), handler);
  const auto port = server.start();
  WsClient ws(port);
  REQUIRE(eventually([&] { return server.counters().clients == 1; }));

  auto export_done = std::async(std::launch::async, [&] { return get(port, "/api/v1/fixes.csv"); });
  REQUIRE(eventually([&] { return gate.waiting.load() == 1; }));

  // The export is stuck in its handler; fixes are published and must arrive meanwhile.
  for (int i = 0; i < 50; ++i) {
    std::string tag = "T";  // not "T" + to_string(i): GCC 12's false -Wrestrict (PR 105651)
    tag += std::to_string(i);
    server.publish(tag, "fused", std::make_shared<const std::string>("fix " + std::to_string(i)));
  }
  for (int i = 0; i < 50; ++i) CHECK(ws.read().value() == "fix " + std::to_string(i));
  CHECK(get(port, "/api/v1/health").result_int() == 200);  // another request too (the second worker)
  CHECK(export_done.wait_for(std::chrono::seconds(0)) == std::future_status::timeout);
  CHECK(rows_sent.load() == 0);

  gate.release();
  const Response csv = export_done.get();
  CHECK(csv.result_int() == 200);
  CHECK(csv.body().size() > 200'000);
  CHECK(csv.body().rfind("199999\r\n") == csv.body().size() - 8);
  server.publish("T0", "fused", std::make_shared<const std::string>("after"));
  CHECK(ws.read().value() == "after");
}

TEST_CASE("a slow buffered handler does not stall fixes on the same io thread", "[workers]") {
  Gate gate;
  RestHandler handler = [&](const HttpRequest&) {
    gate.wait();
    HttpResponse r;
    r.body = "{}";
    return r;
  };
  HttpServer server(one_io_thread(), handler);
  const auto port = server.start();
  WsClient ws(port);
  REQUIRE(eventually([&] { return server.counters().clients == 1; }));
  auto slow = std::async(std::launch::async, [&] { return get(port, "/api/v1/stats"); });
  REQUIRE(eventually([&] { return gate.waiting.load() == 1; }));
  server.publish("T0", "fused", std::make_shared<const std::string>("during"));
  CHECK(ws.read().value() == "during");
  CHECK(server.network_counters().rest_busy == 1);
  gate.release();
  CHECK(slow.get().result_int() == 200);
}

TEST_CASE("when the REST queue is full new requests get 503 with Retry-After", "[workers]") {
  Gate gate;
  RestHandler handler = [&](const HttpRequest&) {
    gate.wait();
    HttpResponse r;
    r.body = "{}";
    return r;
  };
  auto o = one_io_thread();
  o.rest_workers = 1;
  o.rest_queue_limit = 2;
  HttpServer server(o, handler);
  const auto port = server.start();

  std::vector<std::future<Response>> held;
  held.push_back(std::async(std::launch::async, [&] { return get(port, "/api/v1/a"); }));
  REQUIRE(eventually([&] { return gate.waiting.load() == 1; }));  // the worker is busy
  for (int i = 0; i < 2; ++i) held.push_back(std::async(std::launch::async, [&] { return get(port, "/api/v1/b"); }));
  REQUIRE(eventually([&] { return server.network_counters().rest_queued == 2; }));

  const Response refused = get(port, "/api/v1/c");
  CHECK(refused.result_int() == 503);
  CHECK(str(refused[bh::field::retry_after]) == "1");
  CHECK(nlohmann::json::parse(refused.body()).at("error").at("code") == "busy");
  CHECK(server.network_counters().rest_queue_full == 1);
  CHECK(get(port, "/index.html").result_int() == 404);  // static files do not need a worker

  gate.release();
  for (auto& f : held) CHECK(f.get().result_int() == 200);
  CHECK(get(port, "/api/v1/c").result_int() == 200);
}

TEST_CASE("RestWorkers bounds new work but never refuses a continuation", "[workers]") {
  RestWorkers workers(1, 1);
  Gate gate;
  std::atomic<int> ran{0};
  REQUIRE(workers.try_submit([&] { gate.wait(); ++ran; }));
  REQUIRE(eventually([&] { return gate.waiting.load() == 1; }));
  CHECK(workers.try_submit([&] { ++ran; }));
  CHECK_FALSE(workers.try_submit([&] { ++ran; }));
  workers.submit_continuation([&] { ++ran; });
  CHECK(workers.queued() == 2);
  CHECK(workers.refused() == 1);
  gate.release();
  REQUIRE(eventually([&] { return ran.load() == 3; }));
  workers.stop();
  CHECK_FALSE(workers.try_submit([&] { ++ran; }));
}
