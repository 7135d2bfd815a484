// uwbfuse-load: the server load test against the real `uwbfuse serve` on loopback. Not in ctest
// (minutes of two busy cores); results in docs/benchmarks.md.
//
// It plays a TCP serial-over-IP gateway that carries a JSONL stream (the `jsonl` parser) of N
// simulated static tags, each with a 100 Hz IMU and four 10 Hz ranges, paced in real time; connects
// C WebSocket clients of which S read slowly (one message per 100 ms); and after D seconds reports
// the server's resident memory over the run, fix-to-WebSocket latency of the fast clients, what the
// slow clients cost (drops, 1008 closes), whether every fix the pipeline made is in SQLite after
// SIGTERM, and what the stream cost the server per fix (CPU and context switches per thread, client
// write wakeups and frames; from 5 s to the end of the feed).
//
// Latency is a time of the client minus the fix's `ts` (the server's wall clock, CLOCK_REALTIME,
// when the pipeline made the fix, truncated to whole milliseconds: each value is 0 to 1 ms more
// than the true one), for every fix in every frame: "arrival" is when the kernel received the
// frame's last bytes (SO_TIMESTAMPNS, see stamped_socket.h), "read" when the client thread had
// read the frame, which also counts the tool waiting for a core.
//
// Ranging is time-slotted as on real UWB (--range-slots, default 10): tags on one channel cannot
// range at once, so a TDMA schedule spreads them over the 100 ms cycle, tag i in the 10 ms slot
// i mod N. --range-slots 1 makes every tag range in the same 10 ms tick: the worst-case burst.
//
//   uwbfuse-load [--tags 100] [--clients 50] [--slow 5] [--seconds 60] [--io-threads 1]
//                [--client-threads 2] [--batch 0|1] [--range-slots 1..10] [--bin PATH]
#include <signal.h>
#include <unistd.h>
#include <sqlite3.h>

#include <algorithm>
#include <atomic>
#include <boost/asio/steady_timer.hpp>
#include <charconv>
#include <memory>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "bench/proc_status.h"
#include "bench/proc_threads.h"
#include "bench/stamped_socket.h"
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
using uwbfuse::bench::rss_kib;

struct Options {
  int tags = 100, clients = 50, slow = 5, seconds = 60, io_threads = 1, client_threads = 2;
  int range_slots = 10;  // TDMA slots of 10 ms in the 100 ms ranging cycle
  bool batch = false;  // clients subscribe with ?batch=1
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
    else if (k == "--client-threads") o.client_threads = std::max(1, std::stoi(v));
    else if (k == "--batch") o.batch = std::stoi(v) != 0;
    else if (k == "--range-slots") {
      o.range_slots = std::stoi(v);
      if (o.range_slots < 1 || o.range_slots > 10) throw std::runtime_error("--range-slots must be 1 to 10 (10 ms slots in the 100 ms cycle)");
    }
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
  for (int i = 0; i < n; ++i) {
    std::string id = "T";  // not "T" + to_string(i): GCC 12's false -Wrestrict (PR 105651)
    id += std::to_string(i);
    tags.push_back({id, 1 + 8.0 * (i % side) / std::max(1, side - 1), 1 + 8.0 * (i / side) / std::max(1, side - 1), 1.0});
  }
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
// tag, and four ranges for each tag whose TDMA slot the tick is), t on the server's run clock.
void feed(tcp::acceptor& acceptor, const std::vector<Tag>& tags, int range_slots, Clock::time_point run_zero,
          int seconds, std::atomic<long>& measurements, std::atomic<bool>& stop) {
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
    for (std::size_t i = 0; i < tags.size(); ++i) {
      const Tag& tag = tags[i];
      if (tick % 10 == static_cast<long>(i % range_slots) * 10 / range_slots)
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
  std::vector<float> arrival_ms, read_ms;  // fast clients only: latency at arrival and at read
  long fixes = 0;                 // fix messages received (a batch frame counts each fix it holds)
  int close_code = 0;
};

long long now_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// One WebSocket client, asynchronous so a few threads serve all of them: the load tool shares the
// two cores with the server, and 50 threads each waking per frame cost more than the server's own
// fan-out. A fast client reads as fast as it can and records the latency of every fix (found by
// substring, no JSON parse); a slow one reads one frame per 100 ms through a small kernel buffer.
class Client {
 public:
  Client(net::io_context& ioc, int port, bool slow, bool batch, std::size_t expected_fixes, ClientResult& out)
      : ws_(ioc), timer_(ioc), slow_(slow), out_(out) {
    tcp::socket& s = ws_.next_layer().socket();
    s.open(tcp::v4());
    if (slow) s.set_option(net::socket_base::receive_buffer_size(16 * 1024));
    s.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)));
    ws_.next_layer().enable_timestamps();
    ws_.handshake("127.0.0.1", batch ? "/api/v1/stream?batch=1" : "/api/v1/stream");
    if (!slow) {
      out_.arrival_ms.reserve(expected_fixes);
      out_.read_ms.reserve(expected_fixes);
    }
  }
  void start() { read(); }

 private:
  void read() {
    buffer_.consume(buffer_.size());
    ws_.async_read(buffer_, [this](beast::error_code ec, std::size_t) { on_read(ec); });
  }
  void on_read(beast::error_code ec) {
    if (ec) {
      out_.close_code = ws_.reason().code;
      return;
    }
    const auto read_us = now_us(), arrival_us = ws_.next_layer().last_arrival_us();
    const std::string_view data(static_cast<const char*>(buffer_.cdata().data()), buffer_.size());
    for (auto at = data.find("\"ts\":"); at != std::string_view::npos; at = data.find("\"ts\":", at + 5)) {
      ++out_.fixes;
      if (slow_) continue;
      long long ts_ms = 0;
      std::from_chars(data.data() + at + 5, data.data() + data.size(), ts_ms);
      out_.arrival_ms.push_back(static_cast<float>(arrival_us - ts_ms * 1000) / 1000.0f);
      out_.read_ms.push_back(static_cast<float>(read_us - ts_ms * 1000) / 1000.0f);
    }
    if (!slow_) return read();
    timer_.expires_after(std::chrono::milliseconds(100));
    timer_.async_wait([this](beast::error_code e) {
      if (!e) read();
    });
  }

  websocket::stream<uwbfuse::bench::StampedSocket> ws_;
  net::steady_timer timer_;
  beast::flat_buffer buffer_;
  bool slow_;
  ClientResult& out_;
};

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

// CPU seconds the process has used: on a shared machine a steadier measure of what the fan-out
// costs than latency, which also counts waiting for a core.
double cpu_s(int pid) {
  const double s = uwbfuse::bench::proc_cpu_s("/proc/" + std::to_string(pid) + "/stat");
  return s < 0 ? NAN : s;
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

// What the server has done so far, for the per-fix costs over the steady part of the run.
struct Sample {
  double fixes = 0;
  std::string metrics;
  std::map<std::string, uwbfuse::bench::ThreadGroupStats> threads;
};

Sample sample(int port, int pid) {
  Sample s;
  s.metrics = uwbfuse::test::http_get(port, "/metrics").body;
  const auto health = json::parse(uwbfuse::test::http_get(port, "/api/v1/health").body);
  s.fixes = health.at("pipeline").at("fusion").at("fixes").get<double>();
  s.threads = uwbfuse::bench::thread_stats(pid);
  return s;
}

// Per fix between two samples: each thread group's CPU and context switches, and the hub's work.
void print_costs(const Sample& a, const Sample& b, int fast_clients) {
  const double fixes = b.fixes - a.fixes;
  std::printf("server cost per fix          over %.0f fixes (5 s to the end of the feed)\n", fixes);
  for (const auto& [name, t] : b.threads) {
    const auto before = a.threads.count(name) ? a.threads.at(name) : uwbfuse::bench::ThreadGroupStats{};
    std::printf("  thread %-15s x%d  CPU %6.1f us, context switches %.3f voluntary + %.3f involuntary\n", name.c_str(),
                t.threads, 1e6 * (t.cpu_s - before.cpu_s) / fixes, (t.voluntary - before.voluntary) / fixes,
                (t.involuntary - before.involuntary) / fixes);
  }
  auto per_fix = [&](const char* name) { return (metric(b.metrics, name) - metric(a.metrics, name)) / fixes; };
  const double frames = per_fix("uwbfuse_ws_frames_sent_total"), sent = per_fix("uwbfuse_ws_messages_sent_total");
  std::printf("  hub: %.3f client write wakeups (%.4f per fast client), %.3f frames of %.1f messages each\n",
              per_fix("uwbfuse_ws_write_wakeups_total"), per_fix("uwbfuse_ws_write_wakeups_total") / fast_clients, frames,
              frames > 0 ? sent / frames : 0.0);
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
                                              // every client is on loopback: one address
                                              "--max-connections-per-address", "100000",
                                              "--io-threads", std::to_string(o.io_threads), "--log-level", "warn"});
  const auto listening = server.wait_for("listening on http://127.0.0.1:", std::chrono::seconds(20));
  if (!listening) throw std::runtime_error("server did not start:\n" + server.output());
  const int port = uwbfuse::test::port_from_listening_line(*listening);
  const int pid = server.pid();

  std::atomic<bool> stop_feed{false};
  std::vector<ClientResult> results(static_cast<std::size_t>(o.clients));
  // Clients spread round-robin over client_threads io_contexts, one thread each.
  std::vector<std::unique_ptr<net::io_context>> client_ioc;
  for (int i = 0; i < o.client_threads; ++i) client_ioc.push_back(std::make_unique<net::io_context>());
  std::vector<std::unique_ptr<Client>> clients;
  for (int i = 0; i < o.clients; ++i)
    clients.push_back(std::make_unique<Client>(*client_ioc[static_cast<std::size_t>(i % o.client_threads)], port, i < o.slow,
                                               o.batch, static_cast<std::size_t>(o.tags) * 25 * o.seconds,
                                               results[static_cast<std::size_t>(i)]));
  for (auto& c : clients) c->start();
  std::vector<std::thread> threads;
  for (auto& c : client_ioc) threads.emplace_back([&ioc = *c] { ioc.run(); });
  std::atomic<long> measurements{0};
  std::thread feeder(feed, std::ref(acceptor), std::cref(tags), o.range_slots, run_zero, o.seconds, std::ref(measurements), std::ref(stop_feed));

  long rss_first = -1, rss_max = 0, rss_last = 0;
  Sample steady_from;
  for (int s = 0; s < o.seconds; ++s) {
    std::this_thread::sleep_for(std::chrono::seconds(1));
    while (server.read_line(std::chrono::milliseconds(1))) {
    }
    rss_last = rss_kib(pid);
    if (s == 4) {  // after the warm-up (engines made, queues at their working size)
      rss_first = rss_last;
      steady_from = sample(port, pid);
    }
    rss_max = std::max(rss_max, rss_last);
  }
  feeder.join();
  const Sample steady_to = sample(port, pid);
  // The reorder window and the last writes; on a loaded machine the pipeline may still be working
  // through its queue, so wait (at most 60 s) until the queue is empty and the fix count settled.
  json health;
  long long settled_fixes = -1;
  for (int i = 0; i < 120; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(i == 0 ? 2000 : 500));
    health = json::parse(uwbfuse::test::http_get(port, "/api/v1/health").body);
    const long long fixes = health.at("pipeline").at("fusion").at("fixes").get<long long>();
    if (health.at("pipeline").at("queue").at("depth").get<long long>() == 0 && fixes == settled_fixes) break;
    settled_fixes = fixes;
  }
  const std::string metrics = uwbfuse::test::http_get(port, "/metrics").body;
  const double server_cpu_s = cpu_s(pid), load_cpu_s = cpu_s(getpid());
  for (auto& c : client_ioc) c->stop();
  for (auto& t : threads) t.join();
  clients.clear();  // closes the sockets: the server's shutdown need not wait for close replies
  server.signal(SIGTERM);
  const auto code = server.wait(std::chrono::seconds(60));

  const long long pipeline_fixes = health.at("pipeline").at("fusion").at("fixes").get<long long>();
  const long long stored = sqlite_count(dir / "load.db");
  std::vector<float> arrival, read;
  long fast_fixes = 0, slow_fixes = 0;
  int slow_closed = 0;
  for (int i = 0; i < o.clients; ++i) {
    auto& r = results[static_cast<std::size_t>(i)];
    if (i < o.slow) {
      slow_fixes += r.fixes;
      slow_closed += r.close_code == 1008 ? 1 : 0;
    } else {
      fast_fixes += r.fixes;
      arrival.insert(arrival.end(), r.arrival_ms.begin(), r.arrival_ms.end());
      read.insert(read.end(), r.read_ms.begin(), r.read_ms.end());
    }
  }
  std::printf("load: %d tags x (100 Hz IMU + 4 x 10 Hz ranges in %d TDMA slots of 10 ms), %d WebSocket clients (%d slow, %s, %d client threads), %d s\n",
              o.tags, o.range_slots, o.clients, o.slow, o.batch ? "?batch=1" : "one message per fix", o.client_threads, o.seconds);
  std::printf("measurements sent            %ld (%.0f /s)\n", measurements.load(), measurements.load() / double(o.seconds));
  std::printf("fixes made by the pipeline   %lld (%.0f /s)\n", pipeline_fixes, pipeline_fixes / double(o.seconds));
  std::printf("fixes in SQLite after SIGTERM %lld (%s)\n", stored, stored == pipeline_fixes ? "none lost" : "MISMATCH");
  std::printf("server exit status           %d\n", code ? *code : -1);
  std::printf("server RSS                   %.1f MiB at 5 s, %.1f MiB max, %.1f MiB at the end\n", rss_first / 1024.0,
              rss_max / 1024.0, rss_last / 1024.0);
  const long long fast_due = pipeline_fixes * (o.clients - o.slow);
  std::printf("fast clients                 %ld fixes of %lld made x clients (%.0f %%)\n", fast_fixes, fast_due,
              fast_due ? 100.0 * fast_fixes / fast_due : 0.0);
  std::printf("  latency at arrival         p50 %.2f ms, p99 %.2f ms, max %.2f ms\n", percentile(arrival, 0.5),
              percentile(arrival, 0.99), percentile(arrival, 1.0));
  std::printf("  latency at read            p50 %.2f ms, p99 %.2f ms, max %.2f ms\n", percentile(read, 0.5), percentile(read, 0.99),
              percentile(read, 1.0));
  std::printf("CPU used                     server %.1f s, this tool (feed + clients) %.1f s\n", server_cpu_s, load_cpu_s);
  std::printf("slow clients                 %ld fixes read, %d of %d closed 1008\n", slow_fixes, slow_closed, o.slow);
  std::printf("server counters              ws dropped %.0f, ws closed slow %.0f, queue drops %s\n",
              metric(metrics, "uwbfuse_ws_dropped_total"), metric(metrics, "uwbfuse_ws_closed_slow_total"),
              health.at("pipeline").at("queue").dump().c_str());
  print_costs(steady_from, steady_to, o.clients - o.slow);
  fs::remove_all(dir);
  return stored == pipeline_fixes && code && *code == 0 ? 0 : 1;
} catch (const std::exception& e) {
  std::fprintf(stderr, "uwbfuse-load: %s\n", e.what());
  return 2;
}
