// uwbfuse-load: the load test of issue 5 against the real `uwbfuse serve` on loopback. Not in ctest
// (minutes of two busy cores); results in docs/benchmarks.md.
//
// It plays a TCP serial-over-IP gateway that carries a JSONL stream (the `jsonl` parser) of N
// simulated static tags, each with a 100 Hz IMU and four 10 Hz ranges, paced in real time; connects
// C WebSocket clients of which S read slowly (one message per 100 ms); and after D seconds reports
// the server's resident memory over the run, fix-to-WebSocket latency of the fast clients (client
// receive time minus the fix's `ts`, so it includes up to 1 ms of `ts`'s truncation to whole
// milliseconds), what the slow clients cost (drops, 1008 closes), and whether every fix the
// pipeline made is in SQLite after SIGTERM.
//
//   uwbfuse-load [--tags 100] [--clients 50] [--slow 5] [--seconds 60] [--io-threads 1] [--bin PATH]
#include <signal.h>
#include <sqlite3.h>

#include <algorithm>
#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "tests/integration/loopback_client.h"
#include "tests/integration/server_process.h"

namespace {

namespace fs = std::filesystem;
namespace net = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

struct Options {
  int tags = 100, clients = 50, slow = 5, seconds = 60, io_threads = 1;
  std::string bin = UWBFUSE_BIN;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--tags") o.tags = std::stoi(v);
    else if (k == "--clients") o.clients = std::stoi(v);
    else if (k == "--slow") o.slow = std::stoi(v);
    else if (k == "--seconds") o.seconds = std::stoi(v);
    else if (k == "--io-threads") o.io_threads = std::stoi(v);
    else if (k == "--bin") o.bin = v;
    else throw std::runtime_error("unknown option " + k + " (see the comment at the top of bench/load_test.cpp)");
  }
  return o;
}

// A 10 m x 10 m room with an anchor in each corner at 2.5 m; tags on a grid at 1 m height.
const double kAnchors[4][3] = {{0, 0, 2.5}, {10, 0, 2.5}, {0, 10, 2.5}, {10, 10, 2.5}};

struct Tag {
  std::string id;
  double x, y, z;
};

std::vector<Tag> make_tags(int n) {
  std::vector<Tag> tags;
  const int side = static_cast<int>(std::ceil(std::sqrt(n)));
  for (int i = 0; i < n; ++i)
    tags.push_back({"T" + std::to_string(i), 1 + 8.0 * (i % side) / std::max(1, side - 1),
                    1 + 8.0 * (i / side) / std::max(1, side - 1), 1.0});
  return tags;
}

void write_site(const fs::path& path, const std::vector<Tag>& tags, int port) {
  json site{{"version", 1}, {"sources", {{{"name", "load"}, {"parser", "jsonl"},
                                           {"transport", "tcp://127.0.0.1:" + std::to_string(port)}}}}};
  for (int a = 0; a < 4; ++a)
    site["anchors"].push_back({{"id", "A" + std::to_string(a)}, {"x", kAnchors[a][0]}, {"y", kAnchors[a][1]}, {"z", kAnchors[a][2]}});
  for (const auto& t : tags) site["tags"].push_back({{"id", t.id}});
  site["reference_points"] = json::array({{{"name", "C"}, {"x", 5.0}, {"y", 5.0}, {"z", 1.0}}});
  site["queue"] = {{"capacity", 65536}};
  site["reorder"] = {{"capacity", 65536}, {"window_s", 0.1}};
  std::ofstream(path) << site.dump(2);
}

// The gateway: accepts the server's connection and writes every 10 ms tick's lines (IMU for every
// tag, and on every tenth tick four ranges per tag), t on the server's run clock.
void feed(tcp::acceptor& acceptor, const std::vector<Tag>& tags, Clock::time_point run_zero, int seconds,
          std::atomic<long>& measurements, std::atomic<bool>& stop) {
  tcp::socket s(acceptor.get_executor());
  acceptor.accept(s);
  std::mt19937 rng(7);
  std::normal_distribution<double> acc_noise(0, 0.02), gyro_noise(0, 0.002), range_noise(0, 0.03);
  std::string batch;
  char line[256];
  const auto start = Clock::now();
  for (long tick = 0; !stop && tick < seconds * 100L; ++tick) {
    const auto due = start + std::chrono::milliseconds(10 * tick);
    std::this_thread::sleep_until(due);
    const double t = std::chrono::duration<double>(Clock::now() - run_zero).count();
    batch.clear();
    for (const auto& tag : tags) {
      if (tick % 10 == 0)
        for (int a = 0; a < 4; ++a) {
          const double d = std::hypot(tag.x - kAnchors[a][0], tag.y - kAnchors[a][1], tag.z - kAnchors[a][2]);
          std::snprintf(line, sizeof line, "{\"type\":\"range\",\"t\":%.4f,\"tag\":\"%s\",\"anchor\":\"A%d\",\"d\":%.4f}\n", t,
                        tag.id.c_str(), a, d + range_noise(rng));
          batch += line;
          measurements.fetch_add(1, std::memory_order_relaxed);
        }
      std::snprintf(line, sizeof line,
                    "{\"type\":\"imu\",\"t\":%.4f,\"tag\":\"%s\",\"ax\":%.4f,\"ay\":%.4f,\"az\":%.4f,\"gx\":%.5f,\"gy\":%.5f,"
                    "\"gz\":%.5f}\n",
                    t + 0.0001, tag.id.c_str(), acc_noise(rng), acc_noise(rng), 9.81 + acc_noise(rng), gyro_noise(rng),
                    gyro_noise(rng), gyro_noise(rng));
      batch += line;
      measurements.fetch_add(1, std::memory_order_relaxed);
    }
    beast::error_code ec;
    net::write(s, net::buffer(batch), ec);
    if (ec) break;
  }
}

struct ClientResult {
  std::vector<float> latency_ms;  // fast clients only
  long messages = 0;
  int close_code = 0;
};

// One WebSocket client. A fast one reads as fast as it can and records the latency of every fix;
// a slow one reads one message per 100 ms through a small kernel buffer.
void client(int port, bool slow, std::atomic<bool>& stop, ClientResult& out) {
  net::io_context ioc;
  websocket::stream<tcp::socket> ws(ioc);
  ws.next_layer().open(tcp::v4());
  if (slow) ws.next_layer().set_option(net::socket_base::receive_buffer_size(16 * 1024));
  ws.next_layer().connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
  ws.handshake("127.0.0.1", "/api/v1/stream");
  beast::flat_buffer buffer;
  out.latency_ms.reserve(slow ? 0 : 1 << 20);
  while (!stop) {
    beast::error_code ec;
    buffer.consume(buffer.size());
    ws.read(buffer, ec);
    if (ec) {
      out.close_code = ws.reason().code;
      return;
    }
    ++out.messages;
    if (slow) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      continue;
    }
    const auto now_us = std::chrono::duration_cast<std::chrono::microseconds>(
                            std::chrono::system_clock::now().time_since_epoch()).count();
    const auto data = beast::buffers_to_string(buffer.data());
    const auto at = data.find("\"ts\":");
    if (at == std::string::npos) continue;
    const long long ts_ms = std::atoll(data.c_str() + at + 5);
    out.latency_ms.push_back(static_cast<float>(now_us - ts_ms * 1000) / 1000.0f);
  }
  beast::error_code ec;
  ws.next_layer().close(ec);
}

long rss_kib(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  long value = 0;
  while (in >> key) {
    if (key == "VmRSS:") {
      in >> value;
      return value;
    }
    in.ignore(1 << 10, '\n');
  }
  return -1;
}

long long sqlite_count(const fs::path& db) {
  sqlite3* h = nullptr;
  if (sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) return -1;
  sqlite3_stmt* st = nullptr;
  long long n = -1;
  if (sqlite3_prepare_v2(h, "SELECT count(*) FROM fixes", -1, &st, nullptr) == SQLITE_OK && sqlite3_step(st) == SQLITE_ROW)
    n = sqlite3_column_int64(st, 0);
  sqlite3_finalize(st);
  sqlite3_close(h);
  return n;
}

double percentile(std::vector<float>& v, double p) {
  if (v.empty()) return NAN;
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

double metric(const std::string& text, const std::string& name) {
  const auto at = text.find("\n" + name + " ");
  return at == std::string::npos ? NAN : std::atof(text.c_str() + at + name.size() + 2);
}

}  // namespace

int main(int argc, char** argv) try {
  const Options o = parse(argc, argv);
  char tmpl[] = "/tmp/uwbfuse-load-XXXXXX";
  const fs::path dir = mkdtemp(tmpl);
  const auto tags = make_tags(o.tags);

  net::io_context ioc;
  tcp::acceptor acceptor(ioc, tcp::endpoint(net::ip::make_address("127.0.0.1"), 0));
  write_site(dir / "site.json", tags, acceptor.local_endpoint().port());
  const auto run_zero = Clock::now();  // the server's run clock starts a little later: t runs slightly behind
  uwbfuse::test::ServerProcess server(o.bin, {"serve", "--config", (dir / "site.json").string(), "--db",
                                              (dir / "load.db").string(), "--listen", "127.0.0.1:0", "--rate-limit", "0",
                                              "--io-threads", std::to_string(o.io_threads), "--log-level", "warn"});
  const auto listening = server.wait_for("listening on http://127.0.0.1:", std::chrono::seconds(20));
  if (!listening) throw std::runtime_error("server did not start:\n" + server.output());
  const int port = uwbfuse::test::port_from_listening_line(*listening);
  const int pid = server.pid();

  std::atomic<bool> stop_clients{false}, stop_feed{false};
  std::vector<ClientResult> results(static_cast<std::size_t>(o.clients));
  std::vector<std::thread> threads;
  for (int i = 0; i < o.clients; ++i)
    threads.emplace_back(client, port, i < o.slow, std::ref(stop_clients), std::ref(results[static_cast<std::size_t>(i)]));
  std::atomic<long> measurements{0};
  std::thread feeder(feed, std::ref(acceptor), std::cref(tags), run_zero, o.seconds, std::ref(measurements), std::ref(stop_feed));

  long rss_first = -1, rss_max = 0, rss_last = 0;
  for (int s = 0; s < o.seconds; ++s) {
    std::this_thread::sleep_for(std::chrono::seconds(1));
    while (server.read_line(std::chrono::milliseconds(1))) {
    }
    rss_last = rss_kib(pid);
    if (s == 4) rss_first = rss_last;  // after the warm-up (engines made, queues at their working size)
    rss_max = std::max(rss_max, rss_last);
  }
  feeder.join();
  std::this_thread::sleep_for(std::chrono::seconds(2));  // the reorder window and the last writes
  const json health = json::parse(uwbfuse::test::http_get(port, "/api/v1/health").body);
  const std::string metrics = uwbfuse::test::http_get(port, "/metrics").body;
  stop_clients = true;
  server.signal(SIGTERM);
  const auto code = server.wait(std::chrono::seconds(60));
  for (auto& t : threads) t.join();

  const long long pipeline_fixes = health.at("pipeline").at("fusion").at("fixes").get<long long>();
  const long long stored = sqlite_count(dir / "load.db");
  std::vector<float> fast;
  long fast_messages = 0, slow_messages = 0;
  int slow_closed = 0;
  for (int i = 0; i < o.clients; ++i) {
    auto& r = results[static_cast<std::size_t>(i)];
    if (i < o.slow) {
      slow_messages += r.messages;
      slow_closed += r.close_code == 1008 ? 1 : 0;
    } else {
      fast_messages += r.messages;
      fast.insert(fast.end(), r.latency_ms.begin(), r.latency_ms.end());
    }
  }
  std::printf("load: %d tags x (100 Hz IMU + 4 x 10 Hz ranges), %d WebSocket clients (%d slow), %d s\n", o.tags,
              o.clients, o.slow, o.seconds);
  std::printf("measurements sent            %ld (%.0f /s)\n", measurements.load(), measurements.load() / double(o.seconds));
  std::printf("fixes made by the pipeline   %lld (%.0f /s)\n", pipeline_fixes, pipeline_fixes / double(o.seconds));
  std::printf("fixes in SQLite after SIGTERM %lld (%s)\n", stored, stored == pipeline_fixes ? "none lost" : "MISMATCH");
  std::printf("server exit status           %d\n", code ? *code : -1);
  std::printf("server RSS                   %.1f MiB at 5 s, %.1f MiB max, %.1f MiB at the end\n", rss_first / 1024.0,
              rss_max / 1024.0, rss_last / 1024.0);
  std::printf("fast clients                 %ld messages, latency p50 %.2f ms, p99 %.2f ms, max %.2f ms\n", fast_messages,
              percentile(fast, 0.5), percentile(fast, 0.99), percentile(fast, 1.0));
  std::printf("slow clients                 %ld messages read, %d of %d closed 1008\n", slow_messages, slow_closed, o.slow);
  std::printf("server counters              ws dropped %.0f, ws closed slow %.0f, queue drops %s\n",
              metric(metrics, "uwbfuse_ws_dropped_total"), metric(metrics, "uwbfuse_ws_closed_slow_total"),
              health.at("pipeline").at("queue").dump().c_str());
  fs::remove_all(dir);
  return stored == pipeline_fixes && code && *code == 0 ? 0 : 1;
} catch (const std::exception& e) {
  std::fprintf(stderr, "uwbfuse-load: %s\n", e.what());
  return 2;
}
