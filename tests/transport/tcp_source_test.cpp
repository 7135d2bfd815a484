// A source over TCP (the ser2net / serial-over-IP case): a loopback listener serves the real
// TREK1000 capture, drops the connection halfway, stops listening, comes back on the same port;
// the source reports the loss, backs off, reconnects and delivers every range. An SC-AHRS-100D2
// behind a gateway is configured over the connection.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <thread>

#include "drivers/parsers/sc_ahrs_frame.h"
#include "drivers/sim/sc_ahrs_encoder.h"
#include "drivers/transport/tcp_transport.h"
#include "drivers/transport/transport_spec.h"
#include "server/pipeline/live_source.h"
#include "server/pipeline/measurement_fields.h"
#include "test_support.h"

using namespace std::chrono_literals;
using uwbfuse::pipeline::LiveSource;
using uwbfuse::pipeline::MeasurementQueue;
using uwbfuse::pipeline::QueuedMeasurement;
using uwbfuse::pipeline::RunClock;
using uwbfuse::pipeline::SourceConfig;
using uwbfuse::pipeline::SourceState;

namespace {

// Listens on 127.0.0.1 (port 0 = any free one, or a given one to come back on).
int listen_on(std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  REQUIRE(fd >= 0);
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
  REQUIRE(::listen(fd, 4) == 0);
  return fd;
}

std::uint16_t port_of(int fd) {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  return ntohs(a.sin_port);
}

void send_in_odd_chunks(int fd, const std::string& bytes) {
  uwbfuse::test::in_odd_chunks(bytes, [&](const char* p, std::size_t n) {
    REQUIRE(::send(fd, p, n, MSG_NOSIGNAL) == static_cast<ssize_t>(n));
    std::this_thread::sleep_for(1ms);  // separate TCP segments, so reads see the cuts
  });
}

}  // namespace

TEST_CASE("a TCP source reconnects after the gateway drops the connection and goes away", "[tcp]") {
  const auto capture = uwbfuse::test::trek1000_capture();
  if (!capture) {
    WARN("skipped: no TREK1000 capture at " << uwbfuse::test::trek1000_capture_path());
    return;
  }
  const auto expected = uwbfuse::test::range_signature(uwbfuse::test::reference_parse("trek1000", *capture));
  REQUIRE(expected.size() >= 4);
  // Cut inside a line, so the halves only make sense together.
  const std::size_t cut = capture->size() / 2 + 5;
  const std::string first = capture->substr(0, cut), second = capture->substr(cut);

  int listener = listen_on(0);
  const std::uint16_t port = port_of(listener);
  MeasurementQueue queue(1024, 1);
  RunClock clock;
  SourceConfig cfg;
  cfg.name = "uwb0";
  cfg.parser = "trek1000";
  cfg.transport = "tcp://127.0.0.1:" + std::to_string(port);
  LiveSource source(cfg, 0, queue, clock, {0.05, 0.2, 2.0});
  source.start();

  int conn = ::accept(listener, nullptr, nullptr);
  REQUIRE(conn >= 0);
  send_in_odd_chunks(conn, first);
  REQUIRE(uwbfuse::test::wait_until([&] { return source.status().bytes == first.size(); }, 5s));
  // The gateway drops the connection and stops listening: refused attempts until it is back.
  ::close(conn);
  ::close(listener);
  REQUIRE(uwbfuse::test::wait_until([&] { return source.status().failed_attempts >= 2; }, 5s));
  auto st = source.status();
  CHECK(st.disconnects == 1);
  CHECK((st.state == SourceState::BackingOff || st.state == SourceState::Connecting));
  CHECK(st.last_error.find("cannot connect") != std::string::npos);

  listener = listen_on(port);
  conn = ::accept(listener, nullptr, nullptr);
  REQUIRE(conn >= 0);
  send_in_odd_chunks(conn, second);
  const auto got = uwbfuse::test::pop_n(queue, 1000, 2s);
  CHECK(uwbfuse::test::range_signature(got) == expected);
  st = source.status();
  CHECK(st.state == SourceState::Running);
  CHECK(st.connects == 2);
  CHECK(st.bytes == capture->size());
  CHECK(st.bytes_per_s > 0);
  CHECK(st.last_byte_age_s < 5.0);
  source.stop();
  ::close(conn);
  ::close(listener);
}

TEST_CASE("a TCP transport to a port nobody listens on fails with the address and the reason", "[tcp]") {
  const int l = listen_on(0);
  const std::uint16_t port = port_of(l);
  ::close(l);
  uwbfuse::drivers::transport::TcpTransport t({"127.0.0.1", port, 1000}, "tcp://127.0.0.1:" + std::to_string(port));
  try {
    t.open();
    FAIL("connected to a closed port");
  } catch (const uwbfuse::drivers::transport::TransportError& e) {
    const std::string m = e.what();
    CHECK(m.find("127.0.0.1:" + std::to_string(port)) != std::string::npos);
    CHECK(m.find("refused") != std::string::npos);
  }
}

TEST_CASE("a TCP connection that goes quiet is reported silent, dropped and reconnected", "[tcp]") {
  // A half-open connection (the gateway rebooted, a NAT forgot the flow) looks connected forever;
  // only the silence tells. The listener accepts, sends half the capture, then says nothing.
  const auto capture = uwbfuse::test::trek1000_capture();
  if (!capture) {
    WARN("skipped: no TREK1000 capture at " << uwbfuse::test::trek1000_capture_path());
    return;
  }
  const auto reference = uwbfuse::test::reference_parse("trek1000", *capture);
  const auto expected = uwbfuse::test::range_signature(reference);
  const std::size_t cut = capture->size() / 2 + 5;
  int listener = listen_on(0);
  const std::uint16_t port = port_of(listener);
  MeasurementQueue queue(1024, 1);
  RunClock clock;
  SourceConfig cfg;
  cfg.name = "uwb0";
  cfg.parser = "trek1000";
  cfg.transport = "tcp://127.0.0.1:" + std::to_string(port);
  cfg.silent_after_s = 0.4;
  LiveSource source(cfg, 0, queue, clock, {0.05, 0.2, 2.0});
  source.start();

  const int quiet = ::accept(listener, nullptr, nullptr);
  REQUIRE(quiet >= 0);
  send_in_odd_chunks(quiet, capture->substr(0, cut));
  const double sent_at = clock.now_s();
  REQUIRE(uwbfuse::test::wait_until([&] { return source.status().state == SourceState::Silent; }, 3s));
  auto st = source.status();
  CHECK(clock.now_s() - sent_at >= 0.4 * 0.8);  // not before the configured silence
  CHECK(st.silences == 1);
  CHECK(st.silent_reconnects == 0);
  CHECK(st.connects == 1);
  CHECK(st.last_error.find("no bytes for") != std::string::npos);

  // After as long again the source gives up on this connection and dials again; the quiet one
  // stays open on our side, so only the source's own timer can have ended it.
  const int conn = ::accept(listener, nullptr, nullptr);
  REQUIRE(conn >= 0);
  send_in_odd_chunks(conn, capture->substr(cut));
  const auto got = uwbfuse::test::pop_n(queue, reference.size(), 2s);
  CHECK(uwbfuse::test::range_signature(got) == expected);
  st = source.status();
  CHECK(st.silent_reconnects == 1);
  CHECK(st.disconnects == 1);
  CHECK(st.connects == 2);
  CHECK(st.state == SourceState::Running);
  source.stop();
  ::close(conn);
  ::close(quiet);
  ::close(listener);
}

TEST_CASE("a JSONL gateway keeps its own stamps; the source learns when each line happened and ends an epoch at a pause", "[tcp]") {
  // A gateway sends every 100 ms what it measured meanwhile, stamped by its own clock: the IMU
  // samples first, then the range epoch measured in the middle. Its clock is far ahead of the
  // run clock, or behind it.
  for (const double ahead_s : {1000.0, -5.0}) {
    INFO("the gateway's clock is " << ahead_s << " s ahead of the run clock");
    const int listener = listen_on(0);
    MeasurementQueue queue(4096, 1);
    RunClock clock;
    SourceConfig cfg;
    cfg.name = "gw";
    cfg.parser = "jsonl";
    cfg.transport = "tcp://127.0.0.1:" + std::to_string(port_of(listener));
    LiveSource source(cfg, 0, queue, clock, {0.05, 0.2, 2.0});
    source.start();
    const int conn = ::accept(listener, nullptr, nullptr);
    REQUIRE(conn >= 0);
    // Stamps are truncated to the microsecond, so a line never says it happened after it did.
    const auto stamp = [&](double age_s) { return std::floor((clock.now_s() - age_s + ahead_s) * 1e6) / 1e6; };
    constexpr int kBatches = 12;
    for (int batch = 0; batch < kBatches; ++batch) {
      std::string bytes;
      char line[200];
      for (int i = 9; i >= 0; --i) {
        std::snprintf(line, sizeof line,
                      R"({"type":"imu","t":%.6f,"tag":"T0","ax":0,"ay":0,"az":9.81,"gx":0,"gy":0,"gz":0})" "\n", stamp(0.01 * i));
        bytes += line;
      }
      const double range_t = stamp(0.045);
      for (const char* anchor : {"A0", "A1"}) {
        std::snprintf(line, sizeof line, R"({"type":"range","t":%.6f,"tag":"T0","anchor":"%s","d":2.5})" "\n", range_t, anchor);
        bytes += line;
      }
      REQUIRE(::send(conn, bytes.data(), bytes.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(bytes.size()));
      // The epoch ends its batch: it must come with the pause after it, not with the next batch.
      bool epoch = false;
      QueuedMeasurement q;
      const auto deadline = std::chrono::steady_clock::now() + 10s;
      while (!epoch && std::chrono::steady_clock::now() < deadline) {
        if (!queue.pop(q, 20ms)) continue;
        const double t = uwbfuse::pipeline::time_of(q.m);
        CHECK(t > ahead_s - 0.1);  // the gateway's stamp, as sent (at most 90 ms old)
        REQUIRE(std::isfinite(q.happened_s));
        CHECK(q.happened_s >= t - ahead_s - 1e-6);      // not before it happened
        CHECK(q.happened_s <= clock.now_s());           // nor after it arrived
        if (const auto* r = std::get_if<uwbfuse::drivers::RangeReport>(&q.m)) {
          CHECK(r->t == range_t);
          CHECK(r->n == 2);
          epoch = true;
        }
      }
      REQUIRE(epoch);
      std::this_thread::sleep_for(100ms);
    }
    const auto st = source.status();
    CHECK(st.messages == kBatches * 11);  // ten IMU samples and one epoch (its two lines) each
    CHECK(st.clock_resets == 1);       // the connection's; the batches are one steady clock
    source.stop();
    ::close(conn);
    ::close(listener);
  }
}

TEST_CASE("an SC-AHRS-100D2 behind a TCP gateway gets set-rate and start over the connection, frames decode", "[tcp]") {
  const int listener = listen_on(0);
  MeasurementQueue queue(1024, 1);
  RunClock clock;
  SourceConfig cfg;
  cfg.name = "imu0";
  cfg.parser = "sc-ahrs-100d2";
  cfg.tag = "T1";
  cfg.rate_hz = 200;
  cfg.transport = "tcp://127.0.0.1:" + std::to_string(port_of(listener));
  LiveSource source(cfg, 0, queue, clock, {0.05, 0.2, 2.0});
  source.start();
  const int conn = ::accept(listener, nullptr, nullptr);
  REQUIRE(conn >= 0);
  timeval tv{5, 0};
  ::setsockopt(conn, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  // As the manual spells them: set-rate A5 5A 05 A8 C8 <05+A8+C8 = 0x175 -> 75> AA, start A5 5A 04 01 05 AA.
  std::string sent;
  char buf[64];
  for (ssize_t n; sent.size() < 13 && (n = ::recv(conn, buf, sizeof buf, 0)) > 0;) sent.append(buf, static_cast<std::size_t>(n));
  CHECK(sent == std::string("\xA5\x5A\x05\xA8\xC8\x75\xAA\xA5\x5A\x04\x01\x05\xAA", 13));

  std::string frames;
  constexpr int kFrames = 30;
  for (int k = 0; k < kFrames; ++k) {
    uwbfuse::drivers::sim::ScAhrsSample s;
    s.acc = {0.0, 0.05 * k, 9.80665};
    s.millis = 5000u + 5u * static_cast<unsigned>(k);
    const auto f = uwbfuse::drivers::sim::encode_sc_ahrs_frame(s);
    frames.append(reinterpret_cast<const char*>(f.data()), f.size());
  }
  send_in_odd_chunks(conn, frames);
  const auto got = uwbfuse::test::pop_n(queue, kFrames, 5s);
  REQUIRE(got.size() == kFrames);
  for (int k = 0; k < kFrames; ++k) {
    const auto* imu = std::get_if<uwbfuse::drivers::ImuReport>(&got[static_cast<std::size_t>(k)]);
    REQUIRE(imu);
    CHECK(imu->tag == "T1");
    CHECK(std::abs(imu->acc.y() - 0.05 * k) <= 0.5 * uwbfuse::drivers::sc_ahrs::kAccelMs2PerLsb + 1e-12);
  }
  CHECK(source.status().write_errors == 0);
  CHECK(source.status().parser_counters.bad_frames == 0);
  source.stop();
  ::close(conn);
  ::close(listener);
}
