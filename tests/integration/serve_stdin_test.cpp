// The real `uwbfuse serve --config FILE --uwb trek1000@stdin` with the TREK1000 anchor's bytes on
// its standard input (as from `socat /dev/ttyACM0,raw - | uwbfuse serve ...`): the published
// capture, then the simulated kit's lines at their arrival times, while the SC-AHRS-100D2's
// frames come from a paced file named in the configuration file, and a second tag's anchor
// lines (T1) from another: three sources and two tags at once. Fixes appear over REST and the WebSocket; closing stdin finishes that source and
// nothing else: the server keeps serving and the IMU keeps running.
#include <signal.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <fstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "kit_streams.h"
#include "live_probe.h"
#include "loopback_client.h"
#include "server/pipeline/measurement_fields.h"
#include "server_process.h"
#include "test_support.h"

using namespace std::chrono_literals;
using nlohmann::json;
using uwbfuse::test::eventually;
using uwbfuse::test::fix_count;
using uwbfuse::test::health;
using uwbfuse::test::ServerProcess;
using uwbfuse::test::source_named;
using uwbfuse::test::TempDir;
namespace fs = std::filesystem;

TEST_CASE("serve --config FILE --uwb trek1000@stdin, two tags, three sources: closing stdin ends only that source", "[stdin]") {
  const auto capture = uwbfuse::test::trek1000_capture();
  if (!capture) {
    WARN("skipped: no TREK1000 capture at " << uwbfuse::test::trek1000_capture_path());
    return;
  }
  const auto capture_parse = uwbfuse::test::reference_parse("trek1000", *capture);
  const std::size_t capture_messages = capture_parse.size();
  REQUIRE(capture_messages >= 8);
  const auto capture_counters = uwbfuse::test::reference_counters("trek1000", *capture);
  double capture_last_s = 0;  // the anchor's clock at its last line
  for (const auto& m : capture_parse) capture_last_s = std::max(capture_last_s, uwbfuse::pipeline::time_of(m));

  constexpr double kUwbSpan = 4.0;  // s of the anchor's lines sent before stdin closes
  // The IMU's stream now; the anchor's once the capture is in (its clock carries on from it).
  const uwbfuse::test::KitStreams kit = uwbfuse::test::paper_kit_streams(30.0);
  std::string imu;
  for (const auto& c : kit.imu) imu += c.bytes;
  REQUIRE(imu.size() > 10000);
  const double imu_rate = static_cast<double>(imu.size()) / (kit.imu.back().t - kit.imu.front().t + 0.01);

  // Tag T1's ranges, from the same kit with the TREK1000 tag numbered 1, at their byte rate.
  uwbfuse::drivers::sim::PaperDevicesConfig t1_config;
  t1_config.tag_number = 1;
  const auto t1_chunks = uwbfuse::test::paper_kit_streams(30.0, t1_config).uwb;
  std::string t1;
  for (const auto& c : t1_chunks) t1 += c.bytes;
  const double t1_rate = static_cast<double>(t1.size()) / (t1_chunks.back().t - t1_chunks.front().t + 0.01);

  TempDir dir("uwbfuse-stdin");
  const fs::path imu_file = dir.path / "sc-ahrs.bin", t1_file = dir.path / "trek1000-t1.txt";
  std::ofstream(imu_file, std::ios::binary) << imu;
  std::ofstream(t1_file, std::ios::binary) << t1;
  const json config = {
      {"tags", {{{"id", "T0"}}, {{"id", "T1"}}}},
      {"sources",
       {{{"name", "imu0"}, {"parser", "sc-ahrs-100d2"}, {"transport", "file:" + imu_file.string() + "?rate=" + std::to_string(imu_rate)},
         {"tag", "T0"}},
        {{"name", "uwb-t1"}, {"parser", "trek1000"}, {"transport", "file:" + t1_file.string() + "?rate=" + std::to_string(t1_rate)}}}}};
  const fs::path config_file = dir.path / "uwbfuse.json";
  std::ofstream(config_file) << config.dump(2);

  uwbfuse::test::ChildOptions child;
  child.stdin_pipe = true;
  // The anchor on the command line, next to the configuration file's IMU: named uwb0.
  // stderr too: the source events are log lines.
  ServerProcess server("/bin/sh", uwbfuse::test::with_stderr(UWBFUSE_BIN, {"serve", "--config", config_file.string(), "--uwb",
                                                                         "trek1000@stdin", "--listen", "127.0.0.1:0", "--db",
                                                                         (dir.path / "stdin.db").string()}),
                       child);
  const auto listening = server.wait_for("listening on", 20s);
  INFO(server.output());
  REQUIRE(listening);
  const int port = uwbfuse::test::port_from_listening_line(*listening);
  // Open before any fix exists, so every message is a new fix (no snapshot of older ones).
  uwbfuse::test::WsClient ws(port, "/api/v1/stream?tags=T0&sources=uwb");

  // The capture through the pipe: every message of it, no error.
  REQUIRE(server.write_stdin(*capture));
  const auto capture_sent = std::chrono::steady_clock::now();
  CHECK(eventually([&] { return source_named(health(port), "uwb0").at("messages") == capture_messages; }, 5s));
  {
    const json u = source_named(health(port), "uwb0");
    INFO(u.dump(2));
    CHECK(u.at("state") == "running");
    CHECK(u.at("transport") == "stdin");
    CHECK(u.at("bytes") == capture->size());
    CHECK(u.at("bad_frames") == capture_counters.bad_frames);  // its cut last line
    CHECK(u.at("ignored") == capture_counters.ignored);        // its first mr, before any mc
  }

  // Then the kit's lines at their arrival times; fixes arrive on the stream as they are made.
  uwbfuse::drivers::sim::PaperDevicesConfig anchor_config;
  anchor_config.uwb_power_on_ms = uwbfuse::test::continued_clock_ms(
      capture_last_s, std::chrono::duration<double>(std::chrono::steady_clock::now() - capture_sent).count());
  const auto anchor = uwbfuse::test::paper_kit_streams(kUwbSpan, anchor_config).uwb;
  REQUIRE(anchor.size() > 50);
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t sent = 0;
  bool write_ok = true;
  for (const auto& c : anchor) {
    std::this_thread::sleep_until(t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(c.t)));
    write_ok = write_ok && server.write_stdin(c.bytes);
    sent += c.bytes.size();
  }
  CHECK(write_ok);
  // The stream's fixes: the UWB estimator's, of tag T0, in time order.
  double last_t = -1;
  for (int k = 0; k < 10; ++k) {
    const auto msg = ws.read(5s);
    REQUIRE(msg);
    const json fix = json::parse(*msg);
    INFO(*msg);
    CHECK(fix.at("type") == "fix");
    CHECK(fix.at("source") == "uwb");
    CHECK(fix.at("tag") == "T0");
    CHECK(fix.at("t").get<double>() >= last_t);  // the capture's came in one burst: one time
    last_t = fix.at("t").get<double>();
  }
  CHECK(eventually([&] { return fix_count(port, "uwb", "T0") >= 10; }, 5s));
  CHECK(fix_count(port, "uwb", "T1") >= 10);  // the other tag, from the other file, meanwhile
  CHECK(fix_count(port, "fused", "T0") >= 10);
  CHECK(eventually([&] { return source_named(health(port), "uwb0").at("bytes") == capture->size() + sent; }, 5s));
  {
    const json h = health(port);
    INFO(h.dump(2));
    const json u = source_named(h, "uwb0");
    CHECK(u.at("state") == "running");
    CHECK(u.at("messages").get<std::uint64_t>() > capture_messages + 20);  // 4 s of 10 Hz mc + mr + ma
    CHECK(u.at("messages_per_s").get<double>() > 1);
    CHECK(u.at("bad_frames") == capture_counters.bad_frames);
    CHECK(u.at("queue_drops") == 0);
  }

  // End of input: the source is finished, the rest goes on.
  server.close_stdin();
  CHECK(eventually([&] { return source_named(health(port), "uwb0").at("state") == "finished"; }, 5s));
  const auto imu_messages = source_named(health(port), "imu0").at("messages").get<std::uint64_t>();
  CHECK(eventually([&] {
    const json h = health(port);
    return source_named(h, "imu0").at("state") == "running" && source_named(h, "uwb-t1").at("state") == "running" &&
           source_named(h, "imu0").at("messages").get<std::uint64_t>() >= imu_messages + 50;
  }, 5s));
  {
    const json u = source_named(health(port), "uwb0");
    INFO(u.dump(2));
    CHECK(u.at("last_error") == "end of stdin");
    CHECK(u.at("disconnects") == 0);  // an end, not a lost connection
  }

  server.signal(SIGTERM);
  const auto code = server.wait(15s);
  REQUIRE(code);
  CHECK(*code == 0);
  CHECK(server.output().find("info source_state source=uwb0 parser=trek1000 transport=stdin state=finished error=\"end of stdin\"") !=
        std::string::npos);
}
