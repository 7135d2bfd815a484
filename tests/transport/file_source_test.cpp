// file: and stdin sources: recorded device bytes through the real parsers, pacing at a byte
// rate, end of input as the end of the source.
#include <fcntl.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <thread>

#include "drivers/sim/paper_devices.h"
#include "drivers/transport/file_transport.h"
#include "drivers/transport/stdin_transport.h"
#include "server/pipeline/live_source.h"
#include "test_support.h"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace tp = uwbfuse::drivers::transport;
using uwbfuse::pipeline::LiveSource;
using uwbfuse::pipeline::MeasurementQueue;
using uwbfuse::pipeline::RunClock;
using uwbfuse::pipeline::SourceConfig;
using uwbfuse::pipeline::SourceState;

namespace {
fs::path temp_file(const std::string& name, const std::string& bytes) {
  const fs::path p = fs::temp_directory_path() / ("uwbfuse-" + std::to_string(::getpid()) + "-" + name);
  std::ofstream(p, std::ios::binary) << bytes;
  return p;
}

SourceConfig source_config(const std::string& name, const std::string& parser, const std::string& transport) {
  SourceConfig cfg;
  cfg.name = name;
  cfg.parser = parser;
  cfg.transport = transport;
  return cfg;
}

std::string read_all(tp::Transport& t) {
  std::string out;
  std::uint8_t buf[512];
  for (int guard = 0; guard < 100000; ++guard) {
    const auto r = t.read_some(buf, sizeof buf, 200ms);
    if (r.status == tp::ReadStatus::Data) out.append(reinterpret_cast<char*>(buf), r.n);
    else if (r.status != tp::ReadStatus::Timeout) break;
  }
  return out;
}
}  // namespace

TEST_CASE("file:PATH?rate= releases the bytes no faster than the rate, unchanged") {
  std::string bytes;
  for (int i = 0; i < 1200; ++i) bytes.push_back(static_cast<char>(i * 7));
  const fs::path p = temp_file("paced.bin", bytes);
  tp::FileTransport t({p.string(), 4000.0}, "file:" + p.string() + "?rate=4000");
  t.open();
  const auto t0 = std::chrono::steady_clock::now();
  const std::string got = read_all(t);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  CHECK(got == bytes);
  // 1200 bytes at 4000 B/s take 0.3 s; pacing may only be late, never early (minus one 10 ms step).
  CHECK(elapsed >= 0.3 - 0.011);
  CHECK(t.end_is_final());
  fs::remove(p);
}

TEST_CASE("a file source delivers every range of the capture, then is finished") {
  const auto capture = uwbfuse::test::trek1000_capture();
  if (!capture) {
    WARN("skipped: no TREK1000 capture at " << uwbfuse::test::trek1000_capture_path());
    return;
  }
  const auto expected = uwbfuse::test::reference_parse("trek1000", *capture);
  MeasurementQueue queue(1024, 1);
  RunClock clock;
  const SourceConfig cfg = source_config("uwb0", "trek1000", "file:" + uwbfuse::test::trek1000_capture_path());
  LiveSource source(cfg, 0, queue, clock, {0.05, 0.2, 2.0});
  source.start();
  REQUIRE(uwbfuse::test::wait_until([&] { return source.status().state == SourceState::Finished; }, 5s));
  const auto got = uwbfuse::test::pop_n(queue, expected.size() + 1, 300ms);
  CHECK(uwbfuse::test::range_signature(got) == uwbfuse::test::range_signature(expected));
  CHECK(got.size() == expected.size());
  CHECK(source.status().bytes == capture->size());
  CHECK(source.status().connects == 1);
}

TEST_CASE("a missing file backs off and says why") {
  MeasurementQueue queue(16, 1);
  RunClock clock;
  const SourceConfig cfg = source_config("uwb0", "trek1000", "file:/nonexistent/uwbfuse/capture.txt");
  LiveSource source(cfg, 0, queue, clock, {0.05, 1.0, 2.0});
  source.start();
  REQUIRE(uwbfuse::test::wait_until([&] { return source.status().failed_attempts >= 2; }, 5s));
  const auto st = source.status();
  CHECK(st.last_error.find("cannot open /nonexistent/uwbfuse/capture.txt") != std::string::npos);
  CHECK(st.connects == 0);
  // Between attempts the retry time is shown, and never beyond the cap.
  if (st.state == SourceState::BackingOff) CHECK(st.retry_in_s <= 1.0);
}

TEST_CASE("stdin delivers what is written to it, then ends") {
  int fds[2];
  REQUIRE(::pipe(fds) == 0);
  const int saved = ::dup(STDIN_FILENO);
  REQUIRE(::dup2(fds[0], STDIN_FILENO) == STDIN_FILENO);
  ::close(fds[0]);
  const std::string bytes = "mc 01 000003e8 00000000 00000000 00000000 0001 01 00000064 a0:0\r\n";
  REQUIRE(::write(fds[1], bytes.data(), bytes.size()) == static_cast<ssize_t>(bytes.size()));
  ::close(fds[1]);
  tp::StdinTransport t;
  t.open();
  const std::string got = read_all(t);
  ::dup2(saved, STDIN_FILENO);
  ::close(saved);
  CHECK(got == bytes);
  CHECK(t.end_is_final());
}

TEST_CASE("a jsonl recording as a file source keeps its clock and ends with its last, unterminated line") {
  const std::string rec =
      "{\"type\":\"anchor\",\"id\":\"A0\",\"x\":0.0,\"y\":0.0,\"z\":0.3}\n"
      "{\"type\":\"imu\",\"t\":12.34,\"tag\":\"T0\",\"ax\":0.1,\"ay\":0.0,\"az\":9.8,\"gx\":0.0,\"gy\":0.0,\"gz\":0.01}\n"
      "{\"type\":\"range\",\"t\":12.5,\"tag\":\"T0\",\"anchor\":\"A0\",\"d\":1.234}";  // no newline
  const fs::path p = temp_file("rec.jsonl", rec);
  MeasurementQueue queue(64, 1);
  RunClock clock;
  const SourceConfig cfg = source_config("rec", "jsonl", "file:" + p.string());
  LiveSource source(cfg, 0, queue, clock, {0.05, 0.2, 2.0});
  source.start();
  REQUIRE(uwbfuse::test::wait_until([&] { return source.status().state == SourceState::Finished; }, 5s));
  const auto got = uwbfuse::test::pop_n(queue, 3, 500ms);
  REQUIRE(got.size() == 3);
  CHECK(std::holds_alternative<uwbfuse::drivers::AnchorPosition>(got[0]));
  const auto* imu = std::get_if<uwbfuse::drivers::ImuReport>(&got[1]);
  REQUIRE(imu);
  CHECK(imu->t == 12.34);  // a recording is already on one clock: not re-aligned
  const auto* r = std::get_if<uwbfuse::drivers::RangeReport>(&got[2]);
  REQUIRE(r);
  CHECK(r->t == 12.5);
  REQUIRE(r->n == 1);
  CHECK(r->ranges[0].d == 1.234);
  fs::remove(p);
}

namespace {

// The simulated anchor's report lines over its first `span_s` seconds: device-stamped bytes.
std::string simulated_trek1000_bytes(double span_s) {
  uwbfuse::drivers::sim::PaperDevices devices;
  uwbfuse::drivers::sim::DeviceEvent ev;
  std::string out;
  while (devices.next(ev) && ev.t < span_s)
    if (ev.kind == uwbfuse::drivers::sim::DeviceEvent::Kind::UwbBytes)
      out.append(reinterpret_cast<const char*>(ev.bytes.data()), static_cast<std::size_t>(ev.size));
  return out;
}

// Seconds from start() until the source has finished the file.
double seconds_to_finish(const std::string& transport, std::size_t& messages) {
  MeasurementQueue queue(4096, 1);
  RunClock clock;
  const SourceConfig cfg = source_config("uwb0", "trek1000", transport);
  LiveSource source(cfg, 0, queue, clock, {0.05, 0.2, 2.0});
  const double t0 = clock.now_s();
  source.start();
  REQUIRE(uwbfuse::test::wait_until([&] { return source.status().state == SourceState::Finished; }, 10s));
  const double took = clock.now_s() - t0;
  messages = uwbfuse::test::pop_n(queue, 4096, 200ms).size();
  return took;
}

}  // namespace

TEST_CASE("file:PATH?pace=device plays a capture at the pace of its own device timestamps; unpaced is immediate") {
  const std::string bytes = simulated_trek1000_bytes(2.0);
  const auto parsed = uwbfuse::test::reference_parse("trek1000", bytes);
  REQUIRE(parsed.size() > 10);
  const double span = std::visit([](const auto& v) { if constexpr (requires { v.t; }) return v.t; else return 0.0; }, parsed.back()) -
                      std::visit([](const auto& v) { if constexpr (requires { v.t; }) return v.t; else return 0.0; }, parsed.front());
  REQUIRE(span > 1.5);  // s of device time between the first and the last message
  const fs::path p = temp_file("paced.trek", bytes);
  std::size_t paced_messages = 0, fast_messages = 0, double_messages = 0;
  const double paced = seconds_to_finish("file:" + p.string() + "?pace=device", paced_messages);
  const double fast = seconds_to_finish("file:" + p.string(), fast_messages);
  const double doubled = seconds_to_finish("file:" + p.string() + "?pace=device&speed=2", double_messages);
  fs::remove(p);
  INFO("device span " << span << " s, paced " << paced << " s, speed=2 " << doubled << " s, unpaced " << fast << " s");
  CHECK(paced >= 0.8 * span);
  CHECK(doubled >= 0.8 * span / 2);
  CHECK(doubled < paced);
  CHECK(fast < 0.5 * span);
  CHECK(paced_messages == parsed.size());
  CHECK(fast_messages == parsed.size());
  CHECK(double_messages == parsed.size());
}

TEST_CASE("a file longer than the queue waits for the fusion thread: every message arrives, none dropped") {
  const std::string bytes = simulated_trek1000_bytes(20.0);
  const auto parsed = uwbfuse::test::reference_parse("trek1000", bytes);
  REQUIRE(parsed.size() > 100);
  const fs::path p = temp_file("long.trek", bytes);
  MeasurementQueue queue(8, 1);  // far smaller than the file
  RunClock clock;
  const SourceConfig cfg = source_config("uwb0", "trek1000", "file:" + p.string());
  LiveSource source(cfg, 0, queue, clock, {0.05, 0.2, 2.0});
  source.start();
  // A slow consumer: the reader must keep waiting for room rather than drop.
  std::vector<uwbfuse::drivers::Measurement> got;
  uwbfuse::pipeline::QueuedMeasurement m;
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (std::chrono::steady_clock::now() < deadline) {
    if (queue.pop(m, 50ms)) {
      got.push_back(std::move(m.m));
      std::this_thread::sleep_for(200us);
    } else if (source.status().state == SourceState::Finished) {
      break;
    }
  }
  fs::remove(p);
  const auto c = queue.counters();
  CHECK(c.dropped_imu + c.dropped_other == 0);
  CHECK(c.high_water == 8);  // it did fill up
  CHECK(got.size() == parsed.size());
  CHECK(uwbfuse::test::range_signature(got) == uwbfuse::test::range_signature(parsed));
}

TEST_CASE("stop() ends a file source that waits on a full queue; what it still had is counted as dropped") {
  const std::string bytes = simulated_trek1000_bytes(5.0);
  const fs::path p = temp_file("stuck.trek", bytes);
  MeasurementQueue queue(4, 1);  // nobody pops
  RunClock clock;
  const SourceConfig cfg = source_config("uwb0", "trek1000", "file:" + p.string());
  LiveSource source(cfg, 0, queue, clock, {0.05, 0.2, 2.0});
  source.start();
  REQUIRE(uwbfuse::test::wait_until([&] { return queue.counters().depth == 4; }, 5s));
  std::this_thread::sleep_for(300ms);  // longer than one wait slice: it is still waiting, not dropping
  CHECK(queue.counters().dropped_other == 0);
  CHECK(source.status().state == SourceState::Running);
  source.stop();
  fs::remove(p);
  CHECK(source.status().state == SourceState::Stopped);
  const auto c = queue.counters();
  CHECK(c.depth == 4);
  CHECK(c.pushed == 4 + c.dropped_other);  // every message after the stop displaced one, counted
}
