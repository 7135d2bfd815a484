// The real serial path: LiveSource -> SerialTransport -> the real libserialport -> a pseudo-
// terminal whose master side plays the device. Run with tests/transport/pty_shim.c preloaded
// (CTest sets LD_PRELOAD), which only lets libserialport accept a pty; termios, reads, writes and
// timeouts are real. Unplug = closing the master; replug = a new pty behind the same symlink.
#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "drivers/parsers/sc_ahrs_frame.h"
#include "drivers/sim/sc_ahrs_encoder.h"
#include "drivers/transport/serial_transport.h"
#include "server/pipeline/live_source.h"
#include "server/pipeline/measurement_fields.h"
#include "pty_pair.h"
#include "test_support.h"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using uwbfuse::pipeline::LiveSource;
using uwbfuse::pipeline::MeasurementQueue;
using uwbfuse::pipeline::RunClock;
using uwbfuse::pipeline::SourceConfig;
using uwbfuse::pipeline::SourceState;
using uwbfuse::test::point_link;
using uwbfuse::test::Pty;

namespace {

bool shim_loaded() {
  const char* p = std::getenv("LD_PRELOAD");
  return p && std::string(p).find("pty_shim") != std::string::npos;
}

struct TempDir {
  fs::path path;
  TempDir() {
    char tmpl[] = "/tmp/uwbfuse-pty-XXXXXX";
    path = ::mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path); }
};

uwbfuse::drivers::transport::BackoffPolicy fast_reconnect() { return {0.05, 0.2, 2.0}; }

}  // namespace

TEST_CASE("a TREK1000 anchor on a serial port: capture lines in, the same ranges out; unplug and replug",
          "[pty]") {
  if (!shim_loaded()) {
    WARN("skipped: run through CTest (transport.serial_pty), which preloads the pty shim");
    return;
  }
  const auto capture = uwbfuse::test::trek1000_capture();
  if (!capture) {
    WARN("skipped: no TREK1000 capture at " << uwbfuse::test::trek1000_capture_path());
    return;
  }
  const auto expected = uwbfuse::test::reference_parse("trek1000", *capture);
  const auto expected_ranges = uwbfuse::test::range_signature(expected);
  REQUIRE(expected_ranges.size() >= 4);  // the capture holds several mc / mr lines
  // Independent of the parser: the first mc line "mc 07 000004ec 000008ee 0000087e ..." is
  // 0x4ec = 1260 mm, 0x8ee = 2286 mm, 0x87e = 2174 mm from A0, A1, A2.
  bool found_first_mc = false;
  for (const auto& s : expected_ranges) found_first_mc = found_first_mc || s == "T0 mc A0=1260 A1=2286 A2=2174";
  REQUIRE(found_first_mc);

  TempDir dir;
  const fs::path link = dir.path / "ttyTREK";
  auto pty = std::make_unique<Pty>();
  point_link(link, pty->slave);

  MeasurementQueue queue(1024, 1);
  RunClock clock;
  SourceConfig cfg;
  cfg.name = "uwb0";
  cfg.parser = "trek1000";
  cfg.transport = "serial:" + link.string() + "?baud=115200&bits=8&parity=none&stop=1";
  LiveSource source(cfg, 0, queue, clock, fast_reconnect());
  source.start();
  // Write only once the port is configured (raw mode): a cooked tty would rewrite the bytes.
  REQUIRE(uwbfuse::test::wait_until([&] { return source.status().state == SourceState::Running; }, 5s));
  pty->write_all(*capture);
  auto got = uwbfuse::test::pop_n(queue, expected.size(), 5s);
  CHECK(uwbfuse::test::range_signature(got) == expected_ranges);
  CHECK(got.size() == expected.size());
  for (const auto& m : got) {
    const double t = uwbfuse::pipeline::time_of(m);
    CHECK(t >= 0.0);           // on the run clock now, not the device's ~2.9 h
    CHECK(t <= clock.now_s());
  }
  // The counters are published just after the chunk's messages are queued.
  uwbfuse::test::wait_until([&] { return source.status().messages == expected.size(); }, 2s);
  auto st = source.status();
  CHECK(st.bytes == capture->size());
  CHECK(st.messages == expected.size());
  CHECK(st.connects == 1);

  // Unplug: the device end goes away.
  pty->close();
  REQUIRE(uwbfuse::test::wait_until([&] { return source.status().disconnects == 1; }, 5s));
  st = source.status();
  CHECK(st.state != SourceState::Running);
  CHECK(!st.last_error.empty());

  // Replug as a new tty behind the same name.
  pty = std::make_unique<Pty>();
  point_link(link, pty->slave);
  REQUIRE(uwbfuse::test::wait_until([&] { return source.status().connects == 2 && source.status().state == SourceState::Running; }, 5s));
  pty->write_all(*capture);
  // The parser kept its state across the replug, so it saw the capture twice in a row: compare
  // with the second half of one parse of both copies (the capture's cut last line now meets the
  // next copy's first line, and the first `mr` is timed by the first copy's `mc`).
  const auto twice = uwbfuse::test::reference_parse("trek1000", *capture + *capture);
  REQUIRE(twice.size() > expected.size());
  const std::vector<uwbfuse::drivers::Measurement> second(twice.begin() + static_cast<std::ptrdiff_t>(expected.size()),
                                                          twice.end());
  got = uwbfuse::test::pop_n(queue, second.size(), 5s);
  CHECK(got.size() == second.size());
  CHECK(uwbfuse::test::range_signature(got) == uwbfuse::test::range_signature(second));
  uwbfuse::test::wait_until([&] { return source.status().bytes == 2 * capture->size(); }, 2s);
  CHECK(source.status().bytes == 2 * capture->size());
  source.stop();
  CHECK(source.status().state == SourceState::Stopped);
}

TEST_CASE("an SC-AHRS-100D2 on a serial port: set-rate and start are sent on connect, frames decode", "[pty]") {
  if (!shim_loaded()) {
    WARN("skipped: run through CTest (transport.serial_pty), which preloads the pty shim");
    return;
  }
  TempDir dir;
  const fs::path link = dir.path / "ttyAHRS";
  Pty pty;
  point_link(link, pty.slave);
  MeasurementQueue queue(1024, 1);
  RunClock clock;
  SourceConfig cfg;
  cfg.name = "imu0";
  cfg.parser = "sc-ahrs-100d2";
  cfg.tag = "T3";
  cfg.rate_hz = 50;
  cfg.transport = "serial:" + link.string() + "?baud=115200";
  LiveSource source(cfg, 0, queue, clock, fast_reconnect());
  source.start();

  // The commands as the unit's manual spells them: set-rate A5 5A 05 A8 <Hz> <sum> AA with
  // sum = 05 + A8 + 32 = DF (mod 256), then start A5 5A 04 01 05 AA.
  const std::string sent = pty.read_n(13, 5s);
  const std::string want = "\xA5\x5A\x05\xA8\x32\xDF\xAA\xA5\x5A\x04\x01\x05\xAA";
  CHECK(sent == want);

  REQUIRE(uwbfuse::test::wait_until([&] { return source.status().state == SourceState::Running; }, 5s));
  std::string frames;
  constexpr int kFrames = 25;
  for (int k = 0; k < kFrames; ++k) {
    uwbfuse::drivers::sim::ScAhrsSample s;
    s.acc = {0.1 * k, -0.2, 9.80665};
    s.gyro = {0.01, -0.02 * k, 0.03};
    s.millis = 754000u + 20u * static_cast<unsigned>(k);
    const auto f = uwbfuse::drivers::sim::encode_sc_ahrs_frame(s);
    frames.append(reinterpret_cast<const char*>(f.data()), f.size());
  }
  pty.write_all(frames);
  const auto got = uwbfuse::test::pop_n(queue, kFrames, 5s);
  REQUIRE(got.size() == kFrames);
  namespace sc = uwbfuse::drivers::sc_ahrs;
  double last_t = -1;
  for (int k = 0; k < kFrames; ++k) {
    const auto* imu = std::get_if<uwbfuse::drivers::ImuReport>(&got[static_cast<std::size_t>(k)]);
    REQUIRE(imu);
    CHECK(imu->tag == "T3");
    // Within half a device count of what was encoded.
    CHECK(std::abs(imu->acc.x() - 0.1 * k) <= 0.5 * sc::kAccelMs2PerLsb + 1e-12);
    CHECK(std::abs(imu->acc.z() - 9.80665) <= 0.5 * sc::kAccelMs2PerLsb + 1e-12);
    CHECK(std::abs(imu->gyro.y() + 0.02 * k) <= 0.5 * sc::kGyroRadSPerLsb + 1e-12);
    CHECK(imu->t >= last_t);  // device order survives alignment
    last_t = imu->t;
  }
  CHECK(source.status().parser_counters.bad_frames == 0);
}

TEST_CASE("permission denied on a serial device says which group to join and how", "[pty]") {
  if (!shim_loaded() || ::geteuid() != 0) {
    WARN("skipped: needs root (to drop to an unprivileged user) and the pty shim");
    return;
  }
  Pty pty;  // /dev/pts/N: mode 0620 -> no read access for others
  struct stat st {};
  REQUIRE(::stat(pty.slave.c_str(), &st) == 0);
  const struct group* g = ::getgrgid(st.st_gid);
  REQUIRE(g);
  const std::string group_name = g->gr_name;  // "tty" on most systems
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    if (::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(3);
    uwbfuse::drivers::transport::SerialSettings s;
    s.device = pty.slave;
    uwbfuse::drivers::transport::SerialTransport t(s, "serial:" + pty.slave);
    try {
      t.open();
    } catch (const uwbfuse::drivers::transport::TransportError& e) {
      const std::string m = e.what();
      const bool ok = m.find("permission denied") != std::string::npos && m.find("group '" + group_name + "'") != std::string::npos &&
                      m.find("usermod -aG " + group_name + " $USER") != std::string::npos && m.find("log out and in") != std::string::npos;
      if (!ok) std::fprintf(stderr, "unexpected message: %s\n", m.c_str());
      ::_exit(ok ? 0 : 1);
    }
    ::_exit(2);
  }
  int status = 0;
  REQUIRE(::waitpid(child, &status, 0) == child);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);  // 1: wrong message, 2: opened anyway, 3: could not drop root
}

TEST_CASE("a DWM1001 on a serial port: a silent tag is put into lec mode, a talking one is left alone", "[pty]") {
  if (!shim_loaded()) {
    WARN("skipped: run through CTest (transport.serial_pty), which preloads the pty shim");
    return;
  }
  // One lec report as the PANS shell prints it: three anchors with positions and distances (m),
  // then the tag's own solution.
  const std::string lec = "DIST,3,AN0,1A2B,0.00,0.00,0.30,1.23,AN1,3C4D,1.20,0.00,0.30,0.98,AN2,5E6F,0.00,1.20,0.30,1.07,"
                          "POS,0.70,0.60,0.30,87\r\n";
  TempDir dir;
  const fs::path link = dir.path / "ttyDWM";
  SourceConfig cfg;
  cfg.name = "uwb0";
  cfg.parser = "dwm1001";
  cfg.tag = "T2";
  cfg.transport = "serial:" + link.string() + "?baud=115200";
  // Run again for each section (Catch's way): a fresh tag, port and source.
  Pty pty;
  point_link(link, pty.slave);
  MeasurementQueue queue(1024, 1);
  RunClock clock;
  LiveSource source(cfg, 0, queue, clock, fast_reconnect());
  source.start();
  REQUIRE(uwbfuse::test::wait_until([&] { return source.status().state == SourceState::Running; }, 5s));

  SECTION("silent: after listening first, two carriage returns open the shell, then lec starts it") {
    const auto running = std::chrono::steady_clock::now();
    const std::string enter = pty.read_n(2, 5s);
    const double listened = std::chrono::duration<double>(std::chrono::steady_clock::now() - running).count();
    CHECK(enter == "\r\r");
    CHECK(listened >= 1.0);  // it first listened for a tag already printing
    const std::string start = pty.read_n(4, 5s);
    const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - running).count() - listened;
    CHECK(start == "lec\r");
    CHECK(waited >= 0.9);  // the shell takes about a second to come up
    pty.write_all(lec);
    const auto got = uwbfuse::test::pop_n(queue, 4, 5s);  // three anchor positions, one range report
    REQUIRE(got.size() == 4);
    const auto* r = std::get_if<uwbfuse::drivers::RangeReport>(&got[3]);
    REQUIRE(r);
    CHECK(r->tag == "T2");
    CHECK(r->n == 3);
    CHECK(source.status().write_errors == 0);
  }
  SECTION("already printing: nothing is sent (lec is a toggle)") {
    pty.write_all(lec);
    CHECK(uwbfuse::test::pop_n(queue, 4, 5s).size() == 4);
    CHECK(pty.read_n(1, 3s).empty());  // past the listening time: still nothing
  }
}
