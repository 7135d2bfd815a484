// Raw DW1000 TWR timestamp lines: fields reach the distance function exactly (decimal and hex,
// across the 40-bit wrap), the time of flight is fusion's, malformed and rejected lines are
// counted, and the real Hanyang DWM1001 timestamps give back the firmware's own round-trip and
// reply intervals.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "drivers/parsers/raw_twr_parser.h"
#include "fusion/twr/time_of_flight.h"
#include "measurement_text.h"

using namespace uwbfuse::drivers;
using uwbfuse::drivers::test::feed_in_chunks;
namespace ft = uwbfuse::fusion::twr;

namespace {

constexpr std::uint64_t kMod = 1ull << 40;

double ss_distance_40(const RawTwrTimestamps& ts) {
  const auto i = [](std::uint64_t v) { return static_cast<std::int64_t>(v); };
  return ft::ss_twr_distance_m(
      ft::ss_twr_intervals({i(ts.poll_tx), i(ts.poll_rx), i(ts.resp_tx), i(ts.resp_rx)}, ft::TimestampWidth::Bits40));
}

std::string line(const char* tag, const char* anchor, const RawTwrTimestamps& ts, bool hex) {
  char buf[200];
  const char* f = hex ? "twr,%s,%s,0x%llx,0x%llx,0x%llx,0x%llx" : "twr,%s,%s,%llu,%llu,%llu,%llu";
  std::snprintf(buf, sizeof buf, f, tag, anchor, static_cast<unsigned long long>(ts.poll_tx),
                static_cast<unsigned long long>(ts.poll_rx), static_cast<unsigned long long>(ts.resp_tx),
                static_cast<unsigned long long>(ts.resp_rx));
  std::string s = buf;
  if (ts.has_final) {
    std::snprintf(buf, sizeof buf, hex ? ",0x%llx,0x%llx" : ",%llu,%llu", static_cast<unsigned long long>(ts.final_tx),
                  static_cast<unsigned long long>(ts.final_rx));
    s += buf;
  }
  return s + "\n";
}

// An exchange with a known time of flight: both clocks ideal, responder clock offset arbitrary.
RawTwrTimestamps exchange(std::uint64_t t_a, std::uint64_t t_b, std::uint64_t tof, std::uint64_t reply) {
  RawTwrTimestamps ts;
  ts.poll_tx = t_a % kMod;
  ts.poll_rx = (t_b + tof) % kMod;
  ts.resp_tx = (t_b + tof + reply) % kMod;
  ts.resp_rx = (t_a + 2 * tof + reply) % kMod;
  return ts;
}

const RangeReport& range(const Measurement& m) { return std::get<RangeReport>(m); }

}  // namespace

TEST_CASE("raw-twr: timestamps reach the distance function exactly, decimal or hex", "[raw_twr]") {
  std::vector<RawTwrTimestamps> seen;
  RawTwrParser p([&](const RawTwrTimestamps& ts) {
    seen.push_back(ts);
    return ss_distance_40(ts);
  });
  // tof 213 ticks = 213 * 15.65 ps * c/1.0003 = 0.99880 m; reply 1 ms = 63897600 ticks.
  const auto a = exchange(123456789, 987654321098ull, 213, 63897600);
  // Across the 40-bit wrap: poll just before 2^40 on the initiator, the response after it.
  const auto b = exchange(kMod - 1000, kMod - 5, 640, 63897600);
  RawTwrTimestamps c = a;
  c.has_final = true;
  c.final_tx = (a.resp_rx + 40000000) % kMod;
  c.final_rx = (a.resp_tx + 40000000 + 2 * 213) % kMod;
  const auto out = feed_in_chunks(p, line("T0", "A1", a, false) + line("T0", "A2", b, true) + line("T1", "anchor_7", c, true), 5);
  REQUIRE(out.size() == 3);
  REQUIRE(seen.size() == 3);
  CHECK(seen[0].poll_tx == a.poll_tx);
  CHECK(seen[0].resp_rx == a.resp_rx);
  CHECK(seen[1].poll_rx == b.poll_rx);
  CHECK(seen[1].resp_tx == b.resp_tx);
  CHECK_FALSE(seen[1].has_final);
  CHECK(seen[2].has_final);
  CHECK(seen[2].final_tx == c.final_tx);
  CHECK(seen[2].final_rx == c.final_rx);

  const double tick_m = ft::kTickSeconds * ft::kSpeedOfLightAir;
  CHECK(range(out[0]).tag == "T0");
  CHECK(range(out[0]).n == 1);
  CHECK(range(out[0]).ranges[0].anchor == "A1");
  CHECK(range(out[0]).ranges[0].d == Approx(213 * tick_m).epsilon(1e-9));
  CHECK(range(out[1]).ranges[0].d == Approx(640 * tick_m).epsilon(1e-9));   // through the wrap
  CHECK(range(out[2]).tag == "T1");
  CHECK(range(out[2]).ranges[0].anchor == "anchor_7");
  // t: poll_tx on the initiator's clock in seconds.
  CHECK(range(out[0]).t == Approx(123456789 / (128 * 499.2e6)).epsilon(1e-12));
  CHECK(range(out[1]).t == Approx((kMod - 1000) / (128 * 499.2e6)).epsilon(1e-12));
  CHECK(dw1000::kWrapPeriodS == Approx(17.2074).margin(1e-4));
  CHECK(p.counters().messages == 3);
  CHECK(p.counters().bad_frames == 0);
}

TEST_CASE("raw-twr: malformed, out-of-range and rejected exchanges are counted", "[raw_twr]") {
  const char* bad[] = {
      "twr,T0,A1,1,2,3\n",                          // too few fields
      "twr,T0,A1,1,2,3,4,5\n",                      // 8 fields
      "twr,T0,A1,1,2,3,4,5,6,7\n",                  // 10 fields
      "twr,T0,A1,1,2,3,x4\n",                       // not a number
      "twr,T0,A1,1,2,3,0x\n",                       // empty hex
      "twr,T0,A1,1,2,3,1099511627776\n",            // = 2^40
      "twr,T0,A1,1,2,3,0x10000000000\n",            // = 2^40
      "twr,,A1,1,2,3,4\n",                          // empty tag
      "twr,T 0,A1,1,2,3,4\n",                       // space in an id
      "twr,T0,A1234567890123456,1,2,3,4\n",         // id longer than 15
      "twr,T0,A1,-1,2,3,4\n",                       // negative
  };
  for (const char* l : bad) {
    RawTwrParser p(ss_distance_40);
    INFO(l);
    CHECK(feed_in_chunks(p, l, 64).empty());
    CHECK(p.counters().bad_frames == 1);
    CHECK(p.rejected() == 0);
  }
  // The largest timestamp is fine.
  RawTwrParser ok([](const RawTwrTimestamps& ts) { return ts.resp_rx == kMod - 1 ? 1.0 : 0.0; });
  REQUIRE(feed_in_chunks(ok, "twr,T0,A1,1,2,3,1099511627775\n", 64).size() == 1);

  // The ToF code rejects an exchange (non-finite): counted as rejected and bad.
  RawTwrParser nan_parser([](const RawTwrTimestamps&) { return std::nan(""); });
  CHECK(feed_in_chunks(nan_parser, "twr,T0,A1,1,2,3,4\n", 64).empty());
  CHECK(nan_parser.rejected() == 1);
  CHECK(nan_parser.counters().bad_frames == 1);

  // Comments and other text are ignored; binary bytes without a record are bad; long lines too.
  RawTwrParser p(ss_distance_40);
  feed_in_chunks(p, "# logged by the anchor\n\nhello\n" + std::string("\x01\xff\n", 3) +
                        std::string(RawTwrParser::kMaxLine + 1, '1') + "\ntwr,T0,A1,1,2,3,4\n", 3);
  CHECK(p.counters().ignored == 2);
  CHECK(p.counters().bad_frames == 2);
  CHECK(p.overlong_lines() == 1);
  CHECK(p.counters().messages == 1);
}

TEST_CASE("raw-twr: merged records and noise before a record", "[raw_twr]") {
  const auto a = exchange(1000, 2000, 100, 63897600), b = exchange(5000, 6000, 200, 63897600);
  std::string la = line("T0", "A1", a, false), lb = line("T0", "A2", b, true);
  la.pop_back();   // lost newline
  RawTwrParser p(ss_distance_40);
  const auto out = feed_in_chunks(p, std::string("\x7f\x80noise ", 8) + la + lb, 64);
  REQUIRE(out.size() == 2);
  CHECK(range(out[1]).ranges[0].anchor == "A2");
  CHECK(p.counters().resyncs == 1);
}

// Real DWM1001 exchanges (Hanyang outdoor dataset): the four timestamps as the firmware logged
// them (low 32 bits), fed as raw-twr lines; the intervals fusion computes from what the parser
// passed on must equal the firmware's own rtd_init / rtd_resp columns, row by row.
TEST_CASE("raw-twr: real DWM1001 timestamps give the firmware's intervals", "[raw_twr]") {
  const std::string path = std::string(UWBFUSE_DATASETS_DIR) + "/hanyang-outdoor/Static_measurements/LOS/height_100.0cm/10m.csv";
  std::ifstream in(path);
  if (!in) {
    WARN("SKIPPED: " << path << " not found (shared datasets are absent)");
    return;
  }
  std::string header, row;
  std::getline(in, header);
  std::vector<std::string> names;
  {
    std::stringstream ss(header);
    for (std::string f; std::getline(ss, f, ',');) names.push_back(f);
  }
  const auto col = [&](const char* n) {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == n) return i;
    FAIL("column " << n << " missing");
    return std::size_t{0};
  };
  const std::size_t c_ptx = col("poll_tx_ts"), c_prx = col("poll_rx_ts"), c_rtx = col("resp_tx_ts"),
                    c_rrx = col("resp_rx_ts"), c_init = col("rtd_init"), c_resp = col("rtd_resp");
  std::string stream;
  std::vector<std::pair<std::int64_t, std::int64_t>> expected;
  while (std::getline(in, row)) {
    std::vector<std::string> f;
    std::stringstream ss(row);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (f.size() != names.size()) continue;   // the file's summary trailer
    const auto u32 = [&](std::size_t c) { return static_cast<std::uint32_t>(static_cast<std::int32_t>(std::stod(f[c]))); };
    char buf[160];
    // Mix decimal and hex as two loggers might.
    std::snprintf(buf, sizeof buf, expected.size() % 2 ? "twr,T0,A12,%u,%u,%u,%u\n" : "twr,T0,A12,0x%x,0x%x,0x%x,0x%x\n",
                  u32(c_ptx), u32(c_prx), u32(c_rtx), u32(c_rrx));
    stream += buf;
    expected.emplace_back(static_cast<std::int64_t>(std::stod(f[c_init])), static_cast<std::int64_t>(std::stod(f[c_resp])));
  }
  REQUIRE(expected.size() > 50);
  std::vector<ft::SsTwrIntervals> got;
  RawTwrParser p([&](const RawTwrTimestamps& ts) {
    const auto i = [](std::uint64_t v) { return static_cast<std::int64_t>(v); };
    // The logger kept 32 bits: unwrap modulo 2^32.
    const auto iv = ft::ss_twr_intervals({i(ts.poll_tx), i(ts.poll_rx), i(ts.resp_tx), i(ts.resp_rx)}, ft::TimestampWidth::Bits32);
    got.push_back(iv);
    return ft::ss_twr_distance_m(iv);
  });
  const auto out = feed_in_chunks(p, stream, 61);
  REQUIRE(out.size() == expected.size());
  REQUIRE(got.size() == expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k) {
    INFO("row " << k);
    CHECK(got[k].round_ticks == expected[k].first);
    CHECK(got[k].reply_ticks == expected[k].second);
    // The report carries the distance of the firmware's own intervals.
    CHECK(range(out[k]).ranges[0].d == ft::ss_twr_distance_m({expected[k].first, expected[k].second}));
  }
  CHECK(p.counters().bad_frames == 0);
}

// The optional receive-diagnostics tail: rssi and fp_rssi from the DW1000 user manual's
// formulas (4.7.1), values worked out by hand here (not with the header under test).
TEST_CASE("raw-twr: an rxdiag tail gives the range's rssi and fp_rssi", "[raw_twr]") {
  // One Hanyang row's registers (Static LOS, 1 m, 4 m: F1..F3 14563, 14297, 7811, C 7260, N 230).
  // 10 log10(7260 * 2^17 / 230^2) = 42.550; 10 log10((14563^2 + 14297^2 + 7811^2) / 230^2) = 39.555.
  const double rx_db = 10.0 * std::log10(7260.0 * 131072.0 / (230.0 * 230.0));
  const double fp_db = 10.0 * std::log10((14563.0 * 14563.0 + 14297.0 * 14297.0 + 7811.0 * 7811.0) / (230.0 * 230.0));
  REQUIRE(rx_db == Approx(42.550).margin(5e-4));
  REQUIRE(fp_db == Approx(39.555).margin(5e-4));
  const auto a = exchange(123456789, 987654321098ull, 213, 63897600);
  RawTwrTimestamps ds = a;
  ds.has_final = true;
  ds.final_tx = (a.resp_rx + 40000000) % kMod;
  ds.final_rx = (a.resp_tx + 40000000 + 2 * 213) % kMod;
  std::string single = line("T0", "A1", a, false), twice = line("T0", "A2", ds, true), plain = line("T0", "A3", a, false);
  single.insert(single.size() - 1, ",rxdiag,64,14563,14297,7811,7260,230");
  twice.insert(twice.size() - 1, ",rxdiag,16,0x38e3,0x37d9,0x1e83,0x1c5c,0xe6");   // the same values in hex
  RawTwrParser p(ss_distance_40);
  const auto out = feed_in_chunks(p, single + twice + plain, 7);
  REQUIRE(out.size() == 3);
  CHECK(p.counters().bad_frames == 0);
  const auto& r0 = range(out[0]).ranges[0];
  CHECK(r0.rssi == Approx(rx_db - 121.74).margin(1e-9));   // 64 MHz PRF: A = 121.74
  CHECK(r0.fp_rssi == Approx(fp_db - 121.74).margin(1e-9));
  CHECK(r0.rssi == Approx(-79.19).margin(0.005));          // what the Hanyang firmware printed for that row
  CHECK(r0.d == Approx(213 * ft::kTickSeconds * ft::kSpeedOfLightAir).epsilon(1e-9));   // the range is untouched
  const auto& r1 = range(out[1]).ranges[0];
  CHECK(r1.rssi == Approx(rx_db - 113.77).margin(1e-9));   // 16 MHz PRF: A = 113.77
  CHECK(r1.fp_rssi == Approx(fp_db - 113.77).margin(1e-9));
  CHECK(range(out[1]).ranges[0].anchor == "A2");
  // Without the tail nothing is reported.
  CHECK(std::isnan(range(out[2]).ranges[0].rssi));
  CHECK(std::isnan(range(out[2]).ranges[0].fp_rssi));

  // Registers without an estimate: zero first-path amplitudes give no fp_rssi (not -inf); the
  // range itself stands.
  RawTwrParser z(ss_distance_40);
  std::string zero = line("T0", "A1", a, false);
  zero.insert(zero.size() - 1, ",rxdiag,64,0,0,0,7260,230");
  const auto zo = feed_in_chunks(z, zero, 64);
  REQUIRE(zo.size() == 1);
  CHECK(std::isnan(range(zo[0]).ranges[0].fp_rssi));
  CHECK(range(zo[0]).ranges[0].rssi == Approx(rx_db - 121.74).margin(1e-9));
}

TEST_CASE("raw-twr: a malformed rxdiag tail makes the line a bad frame", "[raw_twr]") {
  const char* bad[] = {
      "twr,T0,A1,1,2,3,4,rxdiag,64,1,2,3,4\n",             // a register missing
      "twr,T0,A1,1,2,3,4,rxdiag,64,1,2,3,4,5,6\n",         // one too many
      "twr,T0,A1,1,2,3,4,rxdiag\n",                        // marker only
      "twr,T0,A1,1,2,3,4,diag,64,1,2,3,4,5\n",             // unknown marker
      "twr,T0,A1,1,2,3,4,5,rxdiag,64,1,2,3,4,5\n",         // after 8 fields
      "twr,T0,A1,1,2,3,4,5,6,7,rxdiag,64,1,2,3,4,5\n",     // after 10 fields
      "twr,T0,A1,1,2,3,4,rxdiag,32,1,2,3,4,5\n",           // PRF neither 16 nor 64 MHz
      "twr,T0,A1,1,2,3,4,rxdiag,064,1,2,3,4,5\n",          // PRF spelled otherwise
      "twr,T0,A1,1,2,3,4,rxdiag,64,65536,2,3,4,5\n",       // > 16 bits
      "twr,T0,A1,1,2,3,4,rxdiag,64,1,2,3,0x10000,5\n",     // > 16 bits, hex
      "twr,T0,A1,1,2,3,4,rxdiag,64,1,2,3,4,4096\n",        // RXPACC > 12 bits
      "twr,T0,A1,1,2,3,4,rxdiag,64,1,2,3,4,0\n",           // RXPACC 0: no preamble, no reception
      "twr,T0,A1,1,2,3,4,rxdiag,64,1,-2,3,4,5\n",          // negative
      "twr,T0,A1,1,2,3,4,rxdiag,64,1,2.5,3,4,5\n",         // not an integer
      "twr,T0,A1,1,2,3,4,rxdiag,64,1,,3,4,5\n",            // empty
      "twr,T0,A1,1,2,3,4,5,6,rxdiag,64,1,2,3,4\n",         // double-sided, a register missing
  };
  for (const char* l : bad) {
    int calls = 0;
    RawTwrParser p([&](const RawTwrTimestamps& ts) {
      ++calls;
      return ss_distance_40(ts);
    });
    INFO(l);
    CHECK(feed_in_chunks(p, l, 64).empty());
    CHECK(p.counters().bad_frames == 1);
    CHECK(calls == 0);   // refused before any ranging math
  }
  // The limits themselves are fine.
  RawTwrParser ok([](const RawTwrTimestamps&) { return 1.0; });
  const auto out = feed_in_chunks(ok, "twr,T0,A1,1,2,3,4,rxdiag,64,65535,65535,0xffff,65535,4095\n"
                                      "twr,T0,A1,1,2,3,4,5,6,rxdiag,16,0,0,1,1,1\n", 64);
  REQUIRE(out.size() == 2);
  CHECK(std::isfinite(range(out[0]).ranges[0].fp_rssi));
  CHECK(std::isfinite(range(out[1]).ranges[0].rssi));
  CHECK(ok.counters().bad_frames == 0);
}

// Every row of the Hanyang static recordings (real DWM1001 registers, LOS and NLOS, 2 to 60 m)
// printed as a raw-twr line with its rxdiag tail. The firmware logged its own RSSI and RSSI_fp
// beside the registers: the parser's rssi must equal the firmware's RSSI (the file keeps two
// decimals), which pins the formula, N^2, the 2^17 and the 64 MHz constant on real data. The
// firmware's RSSI_fp is not the user manual's first-path power: it is reproduced, row for row,
// only with FP_AMPL2 in place of FP_AMPL3 (its F1^2 + F2^2 + F2^2), so the parser's fp_rssi
// (the manual's) is checked against the column through that substitution, and shown to differ
// from the column as logged.
TEST_CASE("raw-twr: real DWM1001 receive diagnostics give the firmware's RSSI", "[raw_twr]") {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(UWBFUSE_DATASETS_DIR) / "hanyang-outdoor" / "Static_measurements";
  if (!fs::is_directory(root)) {
    WARN("SKIPPED: " << root << " not found (shared datasets are absent)");
    return;
  }
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file() && e.path().extension() == ".csv") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  REQUIRE(files.size() > 50);
  struct Row {
    unsigned f1, f2, f3, cir, n;
    double rssi, rssi_fp;
  };
  std::vector<Row> rows;
  for (const auto& path : files) {
    std::ifstream in(path);
    std::string header, row;
    std::getline(in, header);
    std::vector<std::string> names;
    std::stringstream hs(header);
    for (std::string f; std::getline(hs, f, ',');) names.push_back(f);
    const auto col = [&](const char* n) {
      const auto it = std::find(names.begin(), names.end(), n);
      REQUIRE(it != names.end());
      return static_cast<std::size_t>(it - names.begin());
    };
    const std::size_t c1 = col("FirstPathAmp1"), c2 = col("FirstPathAmp2"), c3 = col("FirstPathAmp3"),
                      cc = col("Max Growth CIR"), cn = col("Rx Preamble Count"), cr = col("RSSI(dBm)"),
                      cf = col("RSSI_fp(dBm)");
    while (std::getline(in, row)) {
      std::vector<std::string> f;
      std::stringstream ss(row);
      for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
      if (f.size() != names.size()) continue;   // the file's summary trailer
      const auto u = [&](std::size_t c) { return static_cast<unsigned>(std::stod(f[c])); };
      rows.push_back({u(c1), u(c2), u(c3), u(cc), u(cn), std::stod(f[cr]), std::stod(f[cf])});
    }
  }
  REQUIRE(rows.size() > 7000);
  // Twice: the registers as logged, then with FP_AMPL3 := FP_AMPL2 (the firmware's formula).
  std::string as_logged, f3_as_f2;
  char buf[200];
  for (const auto& r : rows) {
    std::snprintf(buf, sizeof buf, "twr,T0,A12,1,2,3,4,rxdiag,64,%u,%u,%u,%u,%u\n", r.f1, r.f2, r.f3, r.cir, r.n);
    as_logged += buf;
    std::snprintf(buf, sizeof buf, "twr,T0,A12,1,2,3,4,rxdiag,64,%u,%u,%u,%u,%u\n", r.f1, r.f2, r.f2, r.cir, r.n);
    f3_as_f2 += buf;
  }
  RawTwrParser p([](const RawTwrTimestamps&) { return 1.0; }), q([](const RawTwrTimestamps&) { return 1.0; });
  const auto out = feed_in_chunks(p, as_logged, 4096), alt = feed_in_chunks(q, f3_as_f2, 4096);
  REQUIRE(out.size() == rows.size());
  REQUIRE(alt.size() == rows.size());
  // dB: the columns keep two decimals; measured worst 0.0050038 dB for rssi, 0.0050014 dB for the
  // firmware's fp (values that sat on a rounding edge in the firmware's own arithmetic).
  constexpr double kPrinted = 0.006;
  std::size_t rssi_match = 0, fp_match_firmware_formula = 0, fp_match_as_logged = 0;
  double worst_rssi = 0, worst_fp = 0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const auto& got = range(out[k]).ranges[0];
    const double e_rssi = std::fabs(got.rssi - rows[k].rssi);
    const double e_fp = std::fabs(range(alt[k]).ranges[0].fp_rssi - rows[k].rssi_fp);
    worst_rssi = std::max(worst_rssi, e_rssi);
    worst_fp = std::max(worst_fp, e_fp);
    rssi_match += e_rssi <= kPrinted;
    fp_match_firmware_formula += e_fp <= kPrinted;
    fp_match_as_logged += std::fabs(got.fp_rssi - rows[k].rssi_fp) <= kPrinted;
  }
  INFO(rows.size() << " rows: rssi matches " << rssi_match << " (worst " << worst_rssi
                   << " dB), fp_rssi with F3 := F2 matches " << fp_match_firmware_formula << " (worst " << worst_fp
                   << " dB), as logged " << fp_match_as_logged);
  CHECK(rssi_match == rows.size());
  CHECK(fp_match_firmware_formula == rows.size());
  CHECK(fp_match_as_logged < rows.size() / 50);   // measured: 49 of 7962 rows (where F3 is close to F2)
}
