// Every parser of the registry, fed thousands of valid frames/lines from its encoder interleaved
// with seeded random garbage: every valid message is still recovered (the output equals the
// output on the clean stream), the counters add up, and every chunk size 1..64 gives identical
// output. Also the registry itself: names, time bases, errors.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <random>

#include "drivers/ids.h"
#include "drivers/parsers/dwm1001_parser.h"
#include "drivers/parsers/parser_registry.h"
#include "drivers/parsers/witmotion_parser.h"
#include "drivers/recording/jsonl_reader.h"
#include "drivers/sim/sc_ahrs_encoder.h"
#include "drivers/sim/trek1000_encoder.h"
#include "fusion/twr/time_of_flight.h"
#include "measurement_text.h"

using namespace uwbfuse::drivers;
using uwbfuse::drivers::test::texts;
namespace ft = uwbfuse::fusion::twr;

namespace {

constexpr int kUnits = 2000;   // frames (or lines, or WitMotion samples) per stream

double twr_distance(const RawTwrTimestamps& ts) {
  const auto i = [](std::uint64_t v) { return static_cast<std::int64_t>(v); };
  return ft::ss_twr_distance_m(
      ft::ss_twr_intervals({i(ts.poll_tx), i(ts.poll_rx), i(ts.resp_tx), i(ts.resp_rx)}, ft::TimestampWidth::Bits40));
}

std::unique_ptr<Parser> make(const std::string& name) {
  ParserOptions o;
  o.tag = "T2";
  o.twr_distance = twr_distance;
  std::string error;
  auto p = make_parser(name, o, &error);
  INFO(error);
  REQUIRE(p);
  return p;
}

std::vector<Measurement> run(Parser& p, const std::string& bytes, std::size_t chunk) {
  std::vector<Measurement> out;
  const MeasurementSink sink = [&](const Measurement& m) { out.push_back(m); };
  const auto* d = reinterpret_cast<const std::uint8_t*>(bytes.data());
  for (std::size_t off = 0; off < bytes.size(); off += chunk) p.feed(d + off, std::min(chunk, bytes.size() - off), sink);
  if (auto* j = dynamic_cast<JsonlReader*>(&p)) j->finish(sink);
  return out;
}

// Valid units of one device format, and how many messages they must give.
struct Stream {
  std::vector<std::string> units;
  std::size_t expected_messages = 0;
  enum class Garbage { Binary, Text, WholeLines } garbage = Garbage::Binary;
  std::vector<std::string> false_starts;   // header look-alikes planted into binary garbage
};

std::string bytes(const auto& a) { return std::string(a.begin(), a.end()); }

Stream trek1000_stream(std::mt19937& rng) {
  Stream s;
  s.garbage = Stream::Garbage::Text;
  std::uniform_real_distribution<double> d(0.1, 30.0);
  for (int i = 0; i < kUnits; ++i) {
    RangeReport r;
    r.n = 4;
    for (int k = 0; k < 4; ++k) r.ranges[k] = {indexed_id('A', k), d(rng)};
    char buf[sim::kMaxTrek1000Line];
    const auto line = sim::make_trek1000_line(r, static_cast<std::uint16_t>(i), static_cast<std::uint8_t>(i), 1000u + 100u * i, 0);
    s.units.emplace_back(buf, sim::encode_trek1000_line(line, buf, sizeof buf));
  }
  s.expected_messages = kUnits;
  return s;
}

Stream sc_ahrs_stream(std::mt19937& rng) {
  Stream s;
  s.false_starts = {"\xA5\x5A", "\xA5\x5A\x25"};
  std::uniform_real_distribution<double> acc(-19.0, 19.0), gyro(-15.0, 15.0);
  for (int i = 0; i < kUnits; ++i) {
    sim::ScAhrsSample x;
    x.acc = {acc(rng), acc(rng), acc(rng)};
    x.gyro = {gyro(rng), gyro(rng), gyro(rng)};
    x.millis = 5000u + 10u * i;
    s.units.push_back(bytes(sim::encode_sc_ahrs_frame(x)));
  }
  s.expected_messages = kUnits;
  return s;
}

Stream witmotion_stream(std::mt19937& rng) {
  Stream s;
  s.false_starts = {"\x55\x51", "\x55\x52", "\x55\x53"};
  std::uniform_int_distribution<int> v(-32768, 32767);
  const auto r = [&] { return static_cast<std::int16_t>(v(rng)); };
  for (int i = 0; i < kUnits; ++i) {
    // One sample: chip time every other sample (the time frame is optional), accel, gyro, angles.
    std::string u;
    if (i % 2 == 0) u += bytes(witmotion::encode_time_frame(24, 1, 2, (i / 3600) % 24, (i / 60) % 60, i % 60, (7 * i) % 1000));
    u += bytes(witmotion::encode_frame(witmotion::kAccel, {r(), r(), r(), r()}));
    u += bytes(witmotion::encode_frame(witmotion::kGyro, {r(), r(), r(), r()}));
    u += bytes(witmotion::encode_frame(witmotion::kAngles, {r(), r(), r(), r()}));
    s.units.push_back(u);
  }
  s.expected_messages = kUnits;
  return s;
}

Stream dwm1001_stream(std::mt19937& rng) {
  Stream s;
  s.garbage = Stream::Garbage::Text;
  const char* ids[4] = {"0E15", "1516", "41B1", "089F"};
  const double pos[4][3] = {{1.75, 4.55, 2.33}, {0.0, 4.55, 2.20}, {1.75, 0.0, 2.20}, {0.0, 0.0, 2.20}};
  std::uniform_real_distribution<double> d(0.0, 9.0), x(-1.0, 5.0);
  std::uniform_int_distribution<int> kind(0, 3), qf(0, 100);
  for (int i = 0; i < kUnits; ++i) {
    char buf[96];
    std::string l;
    if (kind(rng) == 0) {   // les
      for (int k = 0; k < 4; ++k) {
        std::snprintf(buf, sizeof buf, "%s[%.2f,%.2f,%.2f]=%.2f ", ids[k], pos[k][0], pos[k][1], pos[k][2], d(rng));
        l += buf;
      }
      std::snprintf(buf, sizeof buf, "le_us=%d est[%.2f,%.2f,%.2f,%d]", 2000 + i % 1000, x(rng), x(rng), x(rng), qf(rng));
      l += buf;
    } else {   // lec, with the POS block three times in four
      l = "DIST,4";
      for (int k = 0; k < 4; ++k) {
        std::snprintf(buf, sizeof buf, ",AN%d,%s,%.2f,%.2f,%.2f,%.2f", k, ids[k], pos[k][0], pos[k][1], pos[k][2], d(rng));
        l += buf;
      }
      if (kind(rng) != 0) {
        std::snprintf(buf, sizeof buf, ",POS,%.2f,%.2f,%.2f,%d", x(rng), x(rng), x(rng), qf(rng));
        l += buf;
      }
    }
    s.units.push_back(l + "\r\n");
  }
  s.expected_messages = kUnits + 4;   // + the four anchors, announced once
  return s;
}

Stream raw_twr_stream(std::mt19937& rng) {
  Stream s;
  s.garbage = Stream::Garbage::Text;
  std::uniform_int_distribution<std::uint64_t> t(0, (1ull << 40) - 1), tof(0, 20000);
  for (int i = 0; i < kUnits; ++i) {
    const std::uint64_t m = 1ull << 40, a = t(rng), b = t(rng), f = tof(rng), reply = 63897600;
    char buf[200];
    std::snprintf(buf, sizeof buf, i % 2 ? "twr,T%d,A%d,%llu,%llu,%llu,%llu" : "twr,T%d,A%d,0x%llx,0x%llx,0x%llx,0x%llx",
                  i % 3, i % 5, static_cast<unsigned long long>(a), static_cast<unsigned long long>((b + f) % m),
                  static_cast<unsigned long long>((b + f + reply) % m), static_cast<unsigned long long>((a + 2 * f + reply) % m));
    std::string unit = buf;
    if (i % 3 == 0) {   // a third carry the receive-diagnostics tail
      std::snprintf(buf, sizeof buf, ",rxdiag,%d,%u,%u,%u,%u,%u", i % 2 ? 16 : 64, 10000u + i % 5000u, 9000u + i % 4000u,
                    8000u + i % 3000u, 5000u + i % 2000u, 1u + i % 1024u);
      unit += buf;
    }
    s.units.push_back(unit + "\n");
  }
  s.expected_messages = kUnits;
  return s;
}

Stream jsonl_stream(std::mt19937& rng) {
  Stream s;
  s.garbage = Stream::Garbage::WholeLines;   // a recording is a file of lines: noise replaces lines
  std::uniform_real_distribution<double> v(-10.0, 10.0);
  char buf[256];
  for (int i = 0; i < kUnits; ++i) {
    if (i % 2) {
      if (i % 3 == 0)   // with the receive powers, dBm
        std::snprintf(buf, sizeof buf,
                      "{\"type\":\"range\",\"t\":%.17g,\"tag\":\"T0\",\"anchor\":\"A%d\",\"d\":%.17g,\"rssi\":%.17g,"
                      "\"fp_rssi\":%.17g}\n",
                      0.05 * i, i % 4, std::fabs(v(rng)), -80.0 + v(rng), -85.0 + v(rng));
      else
        std::snprintf(buf, sizeof buf, "{\"type\":\"range\",\"t\":%.17g,\"tag\":\"T0\",\"anchor\":\"A%d\",\"d\":%.17g}\n",
                      0.05 * i, i % 4, std::fabs(v(rng)));
    } else {
      std::snprintf(buf, sizeof buf,
                    "{\"type\":\"imu\",\"t\":%.17g,\"tag\":\"T0\",\"ax\":%.17g,\"ay\":%.17g,\"az\":%.17g,\"gx\":%.17g,\"gy\":%.17g,\"gz\":%.17g}\n",
                    0.05 * i, v(rng), v(rng), v(rng), v(rng), v(rng), v(rng));
    }
    s.units.push_back(buf);
  }
  s.expected_messages = kUnits;
  return s;
}

Stream stream_for(const std::string& name, std::mt19937& rng) {
  if (name == "trek1000") return trek1000_stream(rng);
  if (name == "sc-ahrs-100d2") return sc_ahrs_stream(rng);
  if (name == "witmotion") return witmotion_stream(rng);
  if (name == "dwm1001") return dwm1001_stream(rng);
  if (name == "raw-twr") return raw_twr_stream(rng);
  return jsonl_stream(rng);
}

// Garbage between units: each gap gets 1..40 bytes with probability 1/2.
std::string with_garbage(const Stream& s, std::mt19937& rng, std::size_t& gaps) {
  std::uniform_int_distribution<int> coin(0, 1), len(1, 40), byte(0, 255), printable(0x20, 0x7e), plant(0, 5);
  std::string out;
  gaps = 0;
  for (const auto& u : s.units) {
    if (coin(rng)) {
      ++gaps;
      const int n = len(rng);
      std::string g;
      for (int k = 0; k < n; ++k) {
        if (s.garbage == Stream::Garbage::WholeLines) {
          g += static_cast<char>(printable(rng));
        } else {
          g += static_cast<char>(byte(rng));
          // Plant header look-alikes inside binary garbage (not as its very first bytes: right
          // after a frame the parser is in step and a false header there passes the 8-bit
          // checksum with probability 1/256, see docs/devices.md).
          if (!s.false_starts.empty() && plant(rng) == 0)
            g += s.false_starts[static_cast<std::size_t>(byte(rng)) % s.false_starts.size()];
        }
      }
      if (s.garbage == Stream::Garbage::Binary && static_cast<unsigned char>(g[0]) == 0x55 && !s.false_starts.empty() &&
          s.false_starts[0][0] == '\x55')
        g[0] = 0x00;
      if (s.garbage == Stream::Garbage::WholeLines) g += '\n';
      out += g;
    }
    out += u;
  }
  return out;
}

}  // namespace

TEST_CASE("parser registry: every name creates its parser and describes its clock", "[robustness]") {
  REQUIRE(parser_infos().size() == 6);
  for (const auto& info : parser_infos()) {
    INFO(info.name);
    const auto p = make(std::string(info.name));
    CHECK(std::string_view(p->name()) == info.name);
    CHECK(find_parser_info(info.name) == &info);
    CHECK(!info.summary.empty());
    if (info.time == TimeBase::DeviceClock) CHECK(info.wrap_period_s > 0.0);
  }
  CHECK(find_parser_info("trek1000")->wrap_period_s == Approx(4294967.296));
  CHECK(find_parser_info("dwm1001")->time == TimeBase::Arrival);
  CHECK(find_parser_info("jsonl")->time == TimeBase::RunClock);
  CHECK(find_parser_info("nmea") == nullptr);

  std::string error;
  CHECK(make_parser("nmea", {}, &error) == nullptr);
  CHECK(error.find("unknown parser \"nmea\"") != std::string::npos);
  CHECK(error.find("witmotion") != std::string::npos);   // lists what is known
  error.clear();
  CHECK(make_parser("raw-twr", {}, &error) == nullptr);   // no distance function given
  CHECK(error.find("distance function") != std::string::npos);
  CHECK(make_parser("nmea") == nullptr);   // no error sink: still no crash

  ParserOptions o;
  o.tag = "T9";
  const auto w = make_parser("witmotion", o);
  std::vector<Measurement> out;
  const auto a = witmotion::encode_frame(witmotion::kAccel, {1, 2, 3, 0});
  const auto g = witmotion::encode_frame(witmotion::kGyro, {1, 2, 3, 0});
  w->feed(a.data(), a.size(), [&](const Measurement& m) { out.push_back(m); });
  w->feed(g.data(), g.size(), [&](const Measurement& m) { out.push_back(m); });
  REQUIRE(out.size() == 1);
  CHECK(std::get<ImuReport>(out[0]).tag == "T9");   // the tag option reaches the parser
}

TEST_CASE("parser robustness: garbage between valid frames loses nothing, any chunk size", "[robustness]") {
  for (const auto& info : parser_infos()) {
    const std::string name(info.name);
    for (unsigned seed : {1u, 2u}) {
      INFO(name << " seed " << seed);
      std::mt19937 rng(seed * 7919u + static_cast<unsigned>(name.size()));
      const Stream s = stream_for(name, rng);
      std::string clean;
      for (const auto& u : s.units) clean += u;

      auto reference = make(name);
      const auto expected = texts(run(*reference, clean, clean.size()));
      REQUIRE(expected.size() == s.expected_messages);
      CHECK(reference->counters().bad_frames == 0);
      CHECK(reference->counters().resyncs == 0);
      CHECK(reference->counters().messages == expected.size());

      std::size_t gaps = 0;
      const std::string dirty = with_garbage(s, rng, gaps);
      REQUIRE(gaps > kUnits / 3);
      for (std::size_t chunk = 1; chunk <= 64; ++chunk) {
        auto p = make(name);
        const auto out = run(*p, dirty, chunk);
        INFO("chunk " << chunk);
        REQUIRE(texts(out) == expected);
        const ParserCounters& c = p->counters();
        CHECK(c.bytes == dirty.size());
        CHECK(c.messages == out.size());
        // Every garbage gap shows up somewhere: skipped bytes, a bad frame or an ignored line.
        CHECK(c.resyncs + c.bad_frames + c.ignored >= gaps / 4);
        if (auto* w = dynamic_cast<WitMotionParser*>(p.get())) {
          CHECK(w->valid_frames() == 2 * c.messages + c.ignored + w->time_frames());
        }
        if (auto* d = dynamic_cast<Dwm1001Parser*>(p.get())) {
          CHECK(d->range_reports() + d->anchor_updates() == c.messages);
        }
      }
    }
  }
}
