// The real `uwbfuse serve --config FILE` with both sources on serial ports: the TREK1000 anchor
// and the SC-AHRS-100D2 each behind a pseudo-terminal (tests/transport/pty_pair.h), opened by the
// server through the real libserialport with the test-only pty shim preloaded into the server
// process. The anchor first sends the published TREK1000 capture, then both devices play the
// simulated kit's bytes at their arrival times. A corrupt line and a corrupt frame are counted;
// the anchor is unplugged and replugged, then the IMU: each source reports it, retries and
// carries on while the server keeps running and fixing. Afterwards the run's stored fixes equal
// the offline replay of its exported recording.
#include <fcntl.h>
#include <signal.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <atomic>
#include <catch2/catch.hpp>
#include <condition_variable>
#include <fstream>
#include <memory>
#include <mutex>
#include <set>
#include <thread>
#include <tuple>

#include <nlohmann/json.hpp>

#include "fix_csv.h"
#include "kit_streams.h"
#include "live_probe.h"
#include "pty_pair.h"
#include "server/pipeline/measurement_fields.h"
#include "server_process.h"
#include "test_support.h"

using namespace std::chrono_literals;
using nlohmann::json;
using uwbfuse::test::Chunk;
using uwbfuse::test::eventually;
using uwbfuse::test::fix_count;
using uwbfuse::test::health;
using uwbfuse::test::Pty;
using uwbfuse::test::ServerProcess;
using uwbfuse::test::source_named;
using uwbfuse::test::TempDir;
namespace fs = std::filesystem;

namespace {

enum Device { kUwb = 0, kImu = 1 };
constexpr std::size_t kImuFrame = 40;  // SC-AHRS-100D2 frame, bytes

// The two devices on their USB-serial ports: a thread writes each device's chunks to the master
// side of its pty at their arrival times (from start()). An unplugged device's bytes are lost, as
// are those due after a replug until the host has the port open again (send()); until then a tty
// in its default cooked mode would rewrite them. Corrupt bytes given to inject() go out at the
// next message boundary, so they break no real message.
class SerialKit {
 public:
  explicit SerialKit(const fs::path& dir) {
    ports_[kUwb].link = dir / "ttyTREK";
    ports_[kImu].link = dir / "ttyAHRS";
    for (auto& p : ports_) plug(p);
  }
  ~SerialKit() { stop(); }
  // Both devices fall silent (their ports stay open).
  void stop() {
    {
      std::lock_guard lock(mu_);
      quit_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
  }
  std::string link(Device d) const { return ports_[d].link.string(); }
  // The device's end of the current pty, for the test thread (which alone unplugs and replugs).
  Pty& pty(Device d) { return *ports_[d].pty; }

  void start(std::vector<Chunk> uwb, std::vector<Chunk> imu) {
    ports_[kUwb].chunks = std::move(uwb);
    ports_[kImu].chunks = std::move(imu);
    thread_ = std::thread([this] { run(); });
  }
  void send(Device d) {
    std::lock_guard lock(mu_);
    ports_[d].sending = true;
  }
  // The cable comes out: the device's end closes and, as udev does, its by-id name goes away.
  void unplug(Device d) {
    std::lock_guard lock(mu_);
    Port& p = ports_[d];
    p.sending = false;
    p.pty->close();
    fs::remove(p.link);
  }
  // The cable goes back in: a new tty behind the same name; quiet until send(d).
  void replug(Device d) {
    std::lock_guard lock(mu_);
    plug(ports_[d]);
  }
  void inject(Device d, std::string bytes) {
    std::lock_guard lock(mu_);
    ports_[d].inject = std::move(bytes);
  }
  bool injected(Device d) {
    std::lock_guard lock(mu_);
    return ports_[d].inject.empty();
  }
  std::size_t short_writes() {
    std::lock_guard lock(mu_);
    return ports_[kUwb].short_writes + ports_[kImu].short_writes;
  }

 private:
  struct Port {
    fs::path link;
    std::unique_ptr<Pty> pty;
    std::vector<Chunk> chunks;
    std::size_t next = 0;
    std::size_t stream_bytes = 0;  // of the chunks passed, sent or lost
    bool sending = false;
    std::string inject;
    std::size_t short_writes = 0;
  };

  static void plug(Port& p) {
    p.pty = std::make_unique<Pty>();
    // Never block the player: a full tty buffer loses bytes like a real one (counted).
    ::fcntl(p.pty->master, F_SETFL, ::fcntl(p.pty->master, F_GETFL) | O_NONBLOCK);
    uwbfuse::test::point_link(p.link, p.pty->slave);
  }

  static void write_out(Port& p, const std::string& bytes) {
    if (::write(p.pty->master, bytes.data(), bytes.size()) != static_cast<ssize_t>(bytes.size())) ++p.short_writes;
  }

  void run() {
    const auto t0 = std::chrono::steady_clock::now();
    for (;;) {
      Port* p = nullptr;
      for (auto& q : ports_)
        if (q.next < q.chunks.size() && (!p || q.chunks[q.next].t < p->chunks[p->next].t)) p = &q;
      if (!p) return;
      const Chunk& c = p->chunks[p->next++];
      const auto due = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(c.t));
      std::unique_lock lock(mu_);
      if (cv_.wait_until(lock, due, [this] { return quit_; })) return;
      p->stream_bytes += c.bytes.size();
      if (!p->sending) continue;
      write_out(*p, c.bytes);
      const bool boundary = p == &ports_[kUwb] ? c.bytes.back() == '\n' : p->stream_bytes % kImuFrame == 0;
      if (boundary && !p->inject.empty()) {
        write_out(*p, p->inject);
        p->inject.clear();
      }
    }
  }

  std::array<Port, 2> ports_;
  std::thread thread_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool quit_ = false;
};

// The fixes of run 1 in the database, in the order they were made.
std::vector<uwbfuse::test::FixRow> stored_fixes(const fs::path& db) {
  sqlite3* h = nullptr;
  REQUIRE(sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  REQUIRE(sqlite3_prepare_v2(h, "SELECT source, t, x, y FROM fixes WHERE run = 1 ORDER BY id", -1, &st, nullptr) == SQLITE_OK);
  std::vector<uwbfuse::test::FixRow> out;
  while (sqlite3_step(st) == SQLITE_ROW)
    out.push_back({reinterpret_cast<const char*>(sqlite3_column_text(st, 0)), std::llround(sqlite3_column_double(st, 1) * 1e6),
                   sqlite3_column_double(st, 2), sqlite3_column_double(st, 3)});
  sqlite3_finalize(st);
  sqlite3_close(h);
  return out;
}

std::string shim_path() { return UWBFUSE_PTY_SHIM; }

// The commands the unit's manual gives, spelled out here rather than taken from the driver:
// set-rate A5 5A 05 A8 <Hz> <sum> AA with sum = 05 + A8 + Hz (mod 256), then start A5 5A 04 01 05 AA.
std::string sc_ahrs_connect_commands(int hz) {
  const std::string set_rate = {'\xA5', '\x5A', '\x05', '\xA8', static_cast<char>(hz),
                                static_cast<char>((0x05 + 0xA8 + hz) & 0xFF), '\xAA'};
  return set_rate + std::string("\xA5\x5A\x04\x01\x05\xAA", 6);
}

}  // namespace

TEST_CASE("serve --config: a TREK1000 and an SC-AHRS-100D2 on serial ports, each unplugged and replugged", "[serial]") {
  const std::string capture_path = uwbfuse::test::trek1000_capture_path();
  const auto capture = uwbfuse::test::trek1000_capture();
  if (!capture) {
    WARN("skipped: no TREK1000 capture at " << capture_path);
    return;
  }
  const auto capture_parse = uwbfuse::test::reference_parse("trek1000", *capture);
  REQUIRE(capture_parse.size() >= 8);  // its mc, mr and ma lines
  const auto capture_counters = uwbfuse::test::reference_counters("trek1000", *capture);
  double capture_last_s = 0;  // the anchor's clock at its last line
  for (const auto& m : capture_parse) capture_last_s = std::max(capture_last_s, uwbfuse::pipeline::time_of(m));
  // The capture's first mc line with a digit garbled on the way.
  const std::string bad_line = "mc 07 000004ec 000008ez 0000087e 00000000 6cc0 0a 00a0642b a0:0\r\n";

  const uwbfuse::test::KitStreams latencies = uwbfuse::test::paper_kit_streams(0.0);
  TempDir dir("uwbfuse-serial");
  SerialKit devices(dir.path);
  constexpr int kImuHz = 100;
  const std::string uwb_transport = "serial:" + devices.link(kUwb) + "?baud=115200&bits=8&parity=none&stop=1";
  const std::string imu_transport = "serial:" + devices.link(kImu) + "?baud=115200";
  const json config = {
      {"sources",
       {{{"name", "uwb0"}, {"parser", "trek1000"}, {"transport", uwb_transport}, {"min_latency_s", latencies.uwb_message_latency_s}},
        {{"name", "imu0"}, {"parser", "sc-ahrs-100d2"}, {"transport", imu_transport}, {"tag", "T0"}, {"rate_hz", kImuHz},
         {"min_latency_s", latencies.imu_message_latency_s}}}},
      {"reconnect", {{"initial_s", 0.2}, {"max_s", 0.5}}}};
  const fs::path config_file = dir.path / "uwbfuse.json";
  std::ofstream(config_file) << config.dump(2);

  uwbfuse::test::ChildOptions child;
  child.env = {"LD_PRELOAD=" + shim_path(), "ASAN_OPTIONS=verify_asan_link_order=0"};
  // stderr too: the source events are log lines.
  ServerProcess server("/bin/sh", uwbfuse::test::with_stderr(UWBFUSE_BIN, {"serve", "--config", config_file.string(),
                                                                         "--listen", "127.0.0.1:0", "--db",
                                                                         (dir.path / "serial.db").string()}),
                       child);
  const auto listening = server.wait_for("listening on", 20s);
  INFO(server.output());
  REQUIRE(listening);
  const int port = uwbfuse::test::port_from_listening_line(*listening);

  // On connect the server configures the IMU: set-rate, then start.
  CHECK(devices.pty(kImu).read_n(13, 5s) == sc_ahrs_connect_commands(kImuHz));
  // Both ports open (raw mode set) before a device says anything.
  REQUIRE(eventually([&] {
    const json h = health(port);
    return source_named(h, "uwb0").at("state") == "running" && source_named(h, "imu0").at("state") == "running";
  }, 5s));

  // The published capture arrives intact: every message of it, no error.
  devices.pty(kUwb).write_all(*capture);
  const auto capture_sent = std::chrono::steady_clock::now();
  CHECK(eventually([&] { return source_named(health(port), "uwb0").at("messages") == capture_parse.size(); }, 5s));
  {
    const json u = source_named(health(port), "uwb0");
    INFO(u.dump(2));
    CHECK(u.at("bytes") == capture->size());
    CHECK(u.at("bad_frames") == capture_counters.bad_frames);  // its cut last line
    CHECK(u.at("ignored") == capture_counters.ignored);        // its first mr, before any mc
    CHECK(u.at("transport") == uwb_transport);
  }

  // Then both devices talk, the anchor's clock carrying on from the capture's: fixes of both
  // estimators, rates in health.
  uwbfuse::drivers::sim::PaperDevicesConfig kit_config;
  kit_config.uwb_power_on_ms = uwbfuse::test::continued_clock_ms(
      capture_last_s, std::chrono::duration<double>(std::chrono::steady_clock::now() - capture_sent).count());
  uwbfuse::test::KitStreams kit = uwbfuse::test::paper_kit_streams(20.0, kit_config);
  REQUIRE(kit.uwb.size() > 100);
  REQUIRE(kit.imu.size() > 100);
  // A real frame with one bit flipped: its checksum no longer matches.
  std::string bad_frame;
  for (const auto& c : kit.imu) bad_frame += c.bytes;
  bad_frame.resize(kImuFrame);
  REQUIRE(bad_frame.substr(0, 2) == "\xA5\x5A");
  bad_frame[12] = static_cast<char>(bad_frame[12] ^ 0x01);
  devices.send(kUwb);
  devices.send(kImu);
  devices.start(kit.uwb, kit.imu);
  {
    const bool fixing = eventually([&] { return fix_count(port, "uwb") >= 10 && fix_count(port, "fused") >= 10; }, 10s);
    INFO(health(port).dump(2));  // the pipeline's counters say where measurements went
    CHECK(fixing);
  }
  CHECK(eventually([&] {
    const json h = health(port);
    return source_named(h, "uwb0").at("messages_per_s").get<double>() > 1 &&
           source_named(h, "imu0").at("messages_per_s").get<double>() > 20;
  }, 5s));

  // A garbled line and a corrupt frame: each counted once, nothing else lost.
  const json before = health(port);
  const auto uwb_bad = source_named(before, "uwb0").at("bad_frames").get<std::uint64_t>();
  const auto imu_bad = source_named(before, "imu0").at("bad_frames").get<std::uint64_t>();
  devices.inject(kUwb, bad_line);
  devices.inject(kImu, bad_frame);
  REQUIRE(eventually([&] { return devices.injected(kUwb) && devices.injected(kImu); }, 5s));
  CHECK(eventually([&] {
    const json h = health(port);
    return source_named(h, "uwb0").at("bad_frames") == uwb_bad + 1 && source_named(h, "imu0").at("bad_frames") == imu_bad + 1;
  }, 3s));
  {
    const json h = health(port);
    INFO(h.dump(2));
    const json u = source_named(h, "uwb0"), i = source_named(h, "imu0");
    CHECK(u.at("bad_frames") == uwb_bad + 1);
    CHECK(i.at("bad_frames") == imu_bad + 1);
    CHECK(u.at("state") == "running");
    CHECK(i.at("state") == "running");
    CHECK(u.at("bytes_per_s").get<double>() > 100);    // ~65-byte lines at 10 Hz and more
    CHECK(i.at("bytes_per_s").get<double>() > 1000);   // 40-byte frames at 100 Hz
    CHECK(u.at("last_byte_age_s").get<double>() < 2.0);
    CHECK(u.at("queue_drops") == 0);
    CHECK(i.at("queue_drops") == 0);
    CHECK(u.at("connects") == 1);
    CHECK(i.at("connects") == 1);
    // A steady stream over a real pty: its latency jitter must not look like a clock step. The
    // anchor's clock continues the capture's from an estimate of the time in between, so it may
    // step by more than the re-learn margin once, when the kit starts.
    CHECK(u.at("clock_relearns").get<int>() <= 1);
    CHECK(i.at("clock_relearns") == 0);
  }

  // The anchor's cable comes out: the source says so and retries; the IMU carries on.
  devices.unplug(kUwb);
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
    CHECK(u.at("last_error").get<std::string>().find("no serial device at " + devices.link(kUwb)) != std::string::npos);
    CHECK(source_named(h, "imu0").at("state") == "running");
  }
  CHECK((states_seen.count("disconnected") + states_seen.count("backing-off") + states_seen.count("connecting")) > 0);
  const std::size_t fused_while_away = fix_count(port, "fused");

  // It goes back in: the source reopens it by itself and fixes continue.
  const std::size_t uwb_fixes_before = fix_count(port, "uwb");
  devices.replug(kUwb);
  CHECK(eventually([&] {
    const json u = source_named(health(port), "uwb0");
    return u.at("state") == "running" && u.at("connects") == 2;
  }, 5s));
  devices.send(kUwb);
  CHECK(eventually([&] { return fix_count(port, "uwb") >= uwb_fixes_before + 10; }, 5s));
  CHECK(fix_count(port, "fused") > fused_while_away);

  // The IMU's cable: on the way back it is configured again (a unit powers up silent).
  devices.unplug(kImu);
  CHECK(eventually([&] { return source_named(health(port), "imu0").at("disconnects") == 1; }, 5s));
  devices.replug(kImu);
  CHECK(devices.pty(kImu).read_n(13, 5s) == sc_ahrs_connect_commands(kImuHz));
  CHECK(eventually([&] {
    const json i = source_named(health(port), "imu0");
    return i.at("state") == "running" && i.at("connects") == 2;
  }, 5s));
  devices.send(kImu);
  const auto imu_messages = source_named(health(port), "imu0").at("messages").get<std::uint64_t>();
  CHECK(eventually([&] { return source_named(health(port), "imu0").at("messages").get<std::uint64_t>() >= imu_messages + 50; }, 5s));
  CHECK(devices.short_writes() == 0);

  server.signal(SIGTERM);
  const auto code = server.wait(15s);
  REQUIRE(code);
  CHECK(*code == 0);
  // The log told the operator too.
  const std::string out = server.output();
  // The transport has '=' in it, so the log quotes it.
  const std::string uwb_line = "source_state source=uwb0 parser=trek1000 transport=\"" + uwb_transport + "\" state=";
  CHECK(out.find(uwb_line + "running") != std::string::npos);
  CHECK(out.find(uwb_line + "disconnected error=") != std::string::npos);
  CHECK(out.find(uwb_line + "backing-off error=\"no serial device at " + devices.link(kUwb)) != std::string::npos);

  // Every raw measurement was stored: the run exported as a recording and replayed offline gives
  // its fixes again, exactly, unplugs and corrupt bytes included.
  const fs::path recording = dir.path / "run1.jsonl", replayed = dir.path / "replayed.csv";
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"export-recording", "--db", (dir.path / "serial.db").string(), "--run", "1", "--out",
                                 recording.string()},
        std::vector<std::string>{"replay", "--in", recording.string(), "--out", replayed.string()}}) {
    ServerProcess tool(UWBFUSE_BIN, args);
    const auto tool_code = tool.wait(60s);
    INFO(args[0] << ": " << tool.output());
    REQUIRE(tool_code);
    REQUIRE(*tool_code == 0);
  }
  auto by_time = [](std::vector<uwbfuse::test::FixRow> rows) {
    std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) {
      return std::tie(a.source, a.t_us) < std::tie(b.source, b.t_us);
    });
    return rows;
  };
  // The stored fixes, the last range epoch's included (it closes when the sources stop).
  const auto served = by_time(stored_fixes(dir.path / "serial.db"));
  const auto again = by_time(uwbfuse::test::fix_rows(uwbfuse::test::parse_csv(uwbfuse::test::slurp(replayed))));
  REQUIRE(served.size() > 50);
  REQUIRE(again.size() == served.size());
  std::size_t same = 0;
  for (std::size_t k = 0; k < served.size(); ++k)
    same += again[k].source == served[k].source && again[k].t_us == served[k].t_us &&
            std::abs(again[k].x - served[k].x) < 1e-9 && std::abs(again[k].y - served[k].y) < 1e-9;
  CHECK(same == served.size());
}
