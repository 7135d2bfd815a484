// The real `uwbfuse serve --config FILE` with live sources: the simulated kit's exact device bytes
// (drivers/sim/paper_devices.h) arrive as they would from the hardware — the TREK1000 anchor's
// lines from a loopback TCP "gateway" paced at their arrival times, the SC-AHRS-100D2's frames
// from a file paced at their byte rate. Fixes appear over REST, /api/v1/health shows both
// sources; the gateway goes away and comes back, the source reconnects and fixes continue.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <nlohmann/json.hpp>
#include <thread>

#include "kit_streams.h"
#include "live_probe.h"
#include "loopback_client.h"
#include "server_process.h"

using namespace std::chrono_literals;
using nlohmann::json;
using uwbfuse::test::eventually;
using uwbfuse::test::fix_count;
using uwbfuse::test::health;
using uwbfuse::test::source_named;
using uwbfuse::test::TempDir;
using uwbfuse::test::ServerProcess;
namespace fs = std::filesystem;

namespace {

// CLOEXEC: the server is forked from this process and must not inherit the gateway's sockets
// (an inherited listener would keep accepting connections while the gateway is "away").
int listen_on(std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::listen(fd, 4) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

std::uint16_t port_of(int fd) {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  return ntohs(a.sin_port);
}

int accept_within(int listener, std::chrono::milliseconds timeout) {
  pollfd p{listener, POLLIN, 0};
  if (::poll(&p, 1, static_cast<int>(timeout.count())) <= 0) return -1;
  return ::accept4(listener, nullptr, nullptr, SOCK_CLOEXEC);
}

using uwbfuse::test::Chunk;

// A serial-over-IP gateway in front of the anchor: sends each chunk at its arrival time after
// the first connection; the device keeps talking while the gateway is away (those bytes are
// lost), and when it is back it goes on with the chunks due from then.
class Gateway {
 public:
  explicit Gateway(std::vector<Chunk> chunks) : chunks_(std::move(chunks)) {
    listener_ = listen_on(0);
    REQUIRE(listener_ >= 0);
    port_ = port_of(listener_);
    thread_ = std::thread([this] { run(); });
  }
  ~Gateway() {
    {
      std::lock_guard lock(mu_);
      quit_ = true;
    }
    cv_.notify_all();
    thread_.join();
    if (listener_ >= 0) ::close(listener_);
  }
  std::uint16_t port() const { return port_; }
  // Drops the connection and stops listening after the chunks up to time `t` (s).
  void go_away_after(double t) {
    std::lock_guard lock(mu_);
    away_after_ = t;
  }
  bool is_away() {
    std::lock_guard lock(mu_);
    return away_;
  }
  void come_back() {
    std::lock_guard lock(mu_);
    back_ = true;
    cv_.notify_all();
  }
  std::size_t sent_bytes() const { return sent_; }

 private:
  void run() {
    int conn = accept_within(listener_, 10s);
    if (conn < 0) return;
    const auto t0 = std::chrono::steady_clock::now();
    std::size_t i = 0;
    for (; i < chunks_.size(); ++i) {
      const auto due = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(chunks_[i].t));
      {
        std::unique_lock lock(mu_);
        if (cv_.wait_until(lock, due, [this] { return quit_; })) break;
        if (chunks_[i].t > away_after_ && !away_) {
          ::close(conn);
          ::close(listener_);
          listener_ = -1;
          away_ = true;
          if (!cv_.wait_for(lock, 20s, [this] { return back_ || quit_; }) || quit_) return;
          lock.unlock();
          listener_ = listen_on(port_);
          conn = listener_ >= 0 ? accept_within(listener_, 10s) : -1;
          if (conn < 0) return;
          // Skip what the device sent while nobody listened.
          const double now = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          while (i < chunks_.size() && chunks_[i].t < now) ++i;
          if (i == chunks_.size()) break;
          continue;
        }
      }
      if (::send(conn, chunks_[i].bytes.data(), chunks_[i].bytes.size(), MSG_NOSIGNAL) < 0) break;
      sent_ += chunks_[i].bytes.size();
    }
    std::unique_lock lock(mu_);
    cv_.wait_for(lock, 30s, [this] { return quit_; });
    ::close(conn);
  }

  std::vector<Chunk> chunks_;
  int listener_ = -1;
  std::uint16_t port_ = 0;
  std::thread thread_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool quit_ = false, away_ = false, back_ = false;
  double away_after_ = 1e9;
  std::atomic<std::size_t> sent_{0};
};

}  // namespace

TEST_CASE("serve --config: a UWB source over TCP and an IMU source from a file, surviving the gateway going away") {
  constexpr double kSpan = 14.0;  // s of the experiment fed in
  const uwbfuse::test::KitStreams kit = uwbfuse::test::paper_kit_streams(kSpan);
  const std::vector<Chunk>& uwb = kit.uwb;
  std::string imu;
  for (const auto& c : kit.imu) imu += c.bytes;
  const double imu_first = kit.imu.front().t, imu_last = kit.imu.back().t;
  REQUIRE(uwb.size() > 100);
  REQUIRE(imu.size() > 10000);
  // The IMU's frames are evenly spaced, so one byte rate replays them at their own pace.
  const double imu_rate = static_cast<double>(imu.size()) / (imu_last - imu_first + 0.01);

  TempDir dir("uwbfuse-src");
  const fs::path imu_file = dir.path / "sc-ahrs.bin";
  std::ofstream(imu_file, std::ios::binary) << imu;
  Gateway gateway(uwb);
  const json config = {
      {"sources",
       {{{"name", "uwb0"}, {"parser", "trek1000"}, {"transport", "tcp://127.0.0.1:" + std::to_string(gateway.port())},
         {"min_latency_s", kit.uwb_message_latency_s}},
        {{"name", "imu0"}, {"parser", "sc-ahrs-100d2"}, {"transport", "file:" + imu_file.string() + "?rate=" + std::to_string(imu_rate)},
         {"tag", "T0"}}}},
      {"reconnect", {{"initial_s", 0.2}, {"max_s", 0.5}}}};
  const fs::path config_file = dir.path / "uwbfuse.json";
  std::ofstream(config_file) << config.dump(2);

  // stderr too: the source events are log lines.
  ServerProcess server("/bin/sh", uwbfuse::test::with_stderr(UWBFUSE_BIN, {"serve", "--config", config_file.string(),
                                                                         "--listen", "127.0.0.1:0", "--db",
                                                                         (dir.path / "live.db").string()}));
  const auto listening = server.wait_for("listening on", 20s);
  INFO(server.output());
  REQUIRE(listening);
  const int port = uwbfuse::test::port_from_listening_line(*listening);

  // Fixes from both estimators appear over REST.
  CHECK(eventually([&] { return fix_count(port, "uwb") >= 10; }, 8s));
  CHECK(eventually([&] { return fix_count(port, "fused") >= 10; }, 8s));

  // Health: both sources running, with bytes, rates and a fresh last byte.
  CHECK(eventually([&] {
    const json h = health(port);
    const json u = source_named(h, "uwb0"), i = source_named(h, "imu0");
    return u.at("state") == "running" && i.at("state") == "running" && u.at("bytes_per_s").get<double>() > 0 &&
           i.at("bytes_per_s").get<double>() > 0;
  }, 5s));
  {
    const json h = health(port);
    INFO(h.dump(2));
    const json u = source_named(h, "uwb0"), i = source_named(h, "imu0");
    CHECK(u.at("parser") == "trek1000");
    CHECK(u.at("transport") == "tcp://127.0.0.1:" + std::to_string(gateway.port()));
    CHECK(i.at("parser") == "sc-ahrs-100d2");
    CHECK(u.at("bytes").get<double>() > 0);
    CHECK(u.at("messages").get<double>() > 0);
    CHECK(i.at("messages").get<double>() > 100);
    CHECK(u.at("messages_per_s").get<double>() > 1);   // 10 Hz ranging
    CHECK(i.at("messages_per_s").get<double>() > 20);  // 100 Hz frames
    CHECK(u.at("last_byte_age_s").get<double>() < 2.0);
    CHECK(u.at("bad_frames") == 0);
    CHECK(i.at("bad_frames") == 0);
    CHECK(u.at("queue_drops") == 0);
    CHECK(h.at("pipeline").at("queue").at("capacity") == 16384);
  }

  // The gateway goes away: the source says so and backs off; the IMU carries on.
  gateway.go_away_after(5.0);
  REQUIRE(eventually([&] { return gateway.is_away(); }, 8s));
  std::set<std::string> states_seen;
  CHECK(eventually([&] {
    const json u = source_named(health(port), "uwb0");
    states_seen.insert(u.at("state").get<std::string>());
    return u.at("disconnects") == 1 && u.at("failed_attempts").get<int>() >= 1;
  }, 5s));
  {
    const json h = health(port);
    INFO(h.dump(2));
    const json u = source_named(h, "uwb0");
    CHECK(u.at("state") != "running");
    CHECK(u.at("last_error").get<std::string>().find("cannot connect to 127.0.0.1:" + std::to_string(gateway.port())) !=
          std::string::npos);
    if (u.at("state") == "backing-off") CHECK(u.at("retry_in_s").get<double>() <= 0.5);
    CHECK(source_named(h, "imu0").at("state") == "running");
  }
  CHECK((states_seen.count("disconnected") + states_seen.count("backing-off") + states_seen.count("connecting")) > 0);

  // It comes back: the source reconnects by itself and fixes continue.
  const std::size_t uwb_fixes_before = fix_count(port, "uwb");
  gateway.come_back();
  CHECK(eventually([&] {
    const json u = source_named(health(port), "uwb0");
    return u.at("state") == "running" && u.at("connects") == 2;
  }, 5s));
  CHECK(eventually([&] { return fix_count(port, "uwb") >= uwb_fixes_before + 10; }, 5s));

  server.signal(SIGTERM);
  const auto code = server.wait(15s);
  REQUIRE(code);
  CHECK(*code == 0);
  // The log told the operator too, one structured line per change.
  const std::string out = server.output();
  const std::string uwb_line =
      "source_state source=uwb0 parser=trek1000 transport=tcp://127.0.0.1:" + std::to_string(gateway.port()) + " state=";
  CHECK(out.find("info " + uwb_line + "running") != std::string::npos);
  CHECK(out.find("warn " + uwb_line + "disconnected error=\"connection closed by") != std::string::npos);
  CHECK(out.find("warn " + uwb_line + "backing-off error=\"cannot connect to") != std::string::npos);
  // The file's transport text holds '=' (?rate=), so the logger quotes it.
  CHECK(out.find("source_state source=imu0 parser=sc-ahrs-100d2 transport=\"file:") != std::string::npos);
}

TEST_CASE("serve --config with a bad field exits 2 and names the field") {
  TempDir dir("uwbfuse-src");
  const fs::path config_file = dir.path / "bad.json";
  std::ofstream(config_file) << R"({"sources":[{"parser":"trek1000","transport":"serial:/dev/ttyACM0","baud":9600}]})";
  ServerProcess p("/bin/sh", {"-c", std::string(UWBFUSE_BIN) + " serve --config " + config_file.string() +
                                        " --listen 127.0.0.1:0 --db " + (dir.path / "x.db").string() + " 2>&1"});
  const auto code = p.wait(15s);
  REQUIRE(code);
  CHECK(*code == 2);
  CHECK(p.output().find("sources[0].baud: unknown field") != std::string::npos);

  ServerProcess q("/bin/sh", {"-c", std::string(UWBFUSE_BIN) + " serve --uwb trek1000@usb:/dev/ttyACM0 --db " +
                                        (dir.path / "y.db").string() + " 2>&1"});
  const auto code2 = q.wait(15s);
  REQUIRE(code2);
  CHECK(*code2 == 2);
  CHECK(q.output().find("expected serial:DEVICE") != std::string::npos);
}
