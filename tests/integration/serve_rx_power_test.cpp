// The DW1000 receive powers through the live path: `uwbfuse serve --config FILE` with a raw-twr
// source reading exchanges with their rxdiag tails (docs/devices.md) from a file paced at about
// real time. Every raw measurement is stored as its recording line; `export-recording` must give
// back each range's rssi and fp_rssi bit for bit as the parser computed them (checked against
// the parser run here on the same bytes), and `replay` of that export must give the run's fixes.
#include <signal.h>
#include <sqlite3.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <tuple>

#include <nlohmann/json.hpp>

#include "drivers/parsers/raw_twr_parser.h"
#include "drivers/recording/jsonl_reader.h"
#include "fix_csv.h"
#include "live_probe.h"
#include "server_process.h"

using namespace std::chrono_literals;
using nlohmann::json;
using uwbfuse::test::eventually;
using uwbfuse::test::health;
using uwbfuse::test::ServerProcess;
using uwbfuse::test::source_named;
using uwbfuse::test::TempDir;
namespace fs = std::filesystem;
namespace drv = uwbfuse::drivers;

namespace {

struct AnchorAt {
  const char* id;
  double x, y, z;   // m
};
constexpr AnchorAt kAnchors[] = {{"A0", 0.0, 0.0, 0.3}, {"A1", 4.0, 0.0, 0.3}, {"A2", 4.0, 3.0, 2.0}, {"A3", 0.0, 3.0, 1.2}};

// Single-sided exchanges between a still tag at (1.5, 1.2, 1.0) m and each anchor in turn, every
// 25 ms of the tag's clock, with ideal clocks (the responder's offset arbitrary) and a whole
// number of ticks of flight. The registers vary from line to line; A3's first path is weak (an
// NLOS-like gap of about 10 dB).
std::string exchanges(int count) {
  constexpr std::uint64_t kMod = 1ull << 40;
  constexpr double kTickM = 299702547.0 / (128.0 * 499.2e6);   // m per tick, c in air
  constexpr std::uint64_t kReply = 63897600;                   // 1 ms
  std::string out = "# raw-twr with rxdiag, tag T0\n";
  char buf[200];
  for (int k = 0; k < count; ++k) {
    const AnchorAt& a = kAnchors[k % 4];
    const double d = std::sqrt((a.x - 1.5) * (a.x - 1.5) + (a.y - 1.2) * (a.y - 1.2) + (a.z - 1.0) * (a.z - 1.0));
    const auto tof = static_cast<std::uint64_t>(std::llround(d / kTickM));
    const std::uint64_t t_a = (5000000000ull + static_cast<std::uint64_t>(k) * 1597440000ull) % kMod;   // 25 ms steps
    const std::uint64_t t_b = (777000000000ull + static_cast<std::uint64_t>(k) * 1597440000ull) % kMod;
    const unsigned weak = k % 4 == 3 ? 4 : 1;
    std::snprintf(buf, sizeof buf, "twr,T0,%s,%llu,%llu,%llu,%llu,rxdiag,64,%u,%u,%u,%u,%u\n", a.id,
                  static_cast<unsigned long long>(t_a), static_cast<unsigned long long>((t_b + tof) % kMod),
                  static_cast<unsigned long long>((t_b + tof + kReply) % kMod),
                  static_cast<unsigned long long>((t_a + 2 * tof + kReply) % kMod), (14000u + 37u * k % 900u) / weak,
                  (13500u + 53u * k % 700u) / weak, (9000u + 71u * k % 4000u) / weak, 6500u + 29u * k % 1500u,
                  k % 7 ? 230u : 229u);
    out += buf;
  }
  return out;
}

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

std::vector<drv::RangeReport> ranges_of(const std::vector<drv::Measurement>& ms) {
  std::vector<drv::RangeReport> out;
  for (const auto& m : ms)
    if (const auto* r = std::get_if<drv::RangeReport>(&m)) out.push_back(*r);
  return out;
}

}  // namespace

TEST_CASE("serve: raw-twr receive powers are stored, exported bit for bit and replayed", "[rxpower]") {
  constexpr int kExchanges = 160;   // 4 s of the tag's clock
  const std::string bytes = exchanges(kExchanges);

  // What the parser makes of these bytes, here in the test (the distance does not matter).
  std::vector<drv::Measurement> parsed;
  drv::RawTwrParser reference([](const drv::RawTwrTimestamps&) { return 1.0; });
  reference.feed(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(),
                 [&](const drv::Measurement& m) { parsed.push_back(m); });
  const auto want = ranges_of(parsed);
  REQUIRE(want.size() == kExchanges);
  REQUIRE(std::isfinite(want[3].ranges[0].fp_rssi));
  // A3's weak first path: the gap an NLOS weighting would see (about 10 dB, against about 0 dB).
  CHECK(want[3].ranges[0].rssi - want[3].ranges[0].fp_rssi > 8.0);
  CHECK(want[0].ranges[0].rssi - want[0].ranges[0].fp_rssi < 3.0);

  TempDir dir("uwbfuse-rxpower");
  const fs::path input = dir.path / "twr.txt", db = dir.path / "rx.db";
  std::ofstream(input, std::ios::binary) << bytes;
  json anchors = json::array();
  for (const auto& a : kAnchors) anchors.push_back({{"id", a.id}, {"x", a.x}, {"y", a.y}, {"z", a.z}});
  const double rate = static_cast<double>(bytes.size()) / (kExchanges * 0.025);   // bytes/s: about real time
  const json config = {{"anchors", anchors},
                       {"tags", {{{"id", "T0"}}}},
                       {"sources", {{{"name", "uwb0"}, {"parser", "raw-twr"},
                                     {"transport", "file:" + input.string() + "?rate=" + std::to_string(rate)}}}}};
  const fs::path config_file = dir.path / "site.json";
  std::ofstream(config_file) << config.dump(2);

  ServerProcess server(UWBFUSE_BIN, {"serve", "--config", config_file.string(), "--listen", "127.0.0.1:0", "--db", db.string()});
  const auto listening = server.wait_for("listening on", 20s);
  INFO(server.output());
  REQUIRE(listening);
  const int port = uwbfuse::test::port_from_listening_line(*listening);
  CHECK(eventually([&] { return source_named(health(port), "uwb0").at("state") == "finished"; }, 30s));
  {
    const json u = source_named(health(port), "uwb0");
    INFO(u.dump(2));
    CHECK(u.at("messages") == kExchanges);
    CHECK(u.at("bad_frames") == 0);
    CHECK(u.at("ignored") == 1);   // the comment line
  }
  server.signal(SIGTERM);
  const auto code = server.wait(15s);
  REQUIRE(code);
  CHECK(*code == 0);

  const fs::path recording = dir.path / "run1.jsonl", replayed = dir.path / "replayed.csv";
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"export-recording", "--db", db.string(), "--run", "1", "--out", recording.string()},
        std::vector<std::string>{"replay", "--in", recording.string(), "--out", replayed.string()}}) {
    ServerProcess tool(UWBFUSE_BIN, args);
    const auto tool_code = tool.wait(60s);
    INFO(args[0] << ": " << tool.output());
    REQUIRE(tool_code);
    REQUIRE(*tool_code == 0);
  }

  // The exported range lines hold every power exactly as parsed.
  std::vector<drv::Measurement> exported;
  drv::JsonlReader reader;
  std::string error;
  REQUIRE(drv::read_jsonl_file(recording.string(), [&](const drv::Measurement& m) { exported.push_back(m); }, reader, &error));
  CHECK(reader.malformed() == 0);
  const auto got = ranges_of(exported);
  REQUIRE(got.size() == want.size());
  std::size_t same = 0;
  for (std::size_t k = 0; k < got.size(); ++k) {
    REQUIRE(got[k].n == 1);
    const auto& g = got[k].ranges[0];
    const auto& w = want[k].ranges[0];
    same += g.anchor == w.anchor && std::memcmp(&g.rssi, &w.rssi, sizeof g.rssi) == 0 &&
            std::memcmp(&g.fp_rssi, &w.fp_rssi, sizeof g.fp_rssi) == 0;
  }
  CHECK(same == want.size());
  const std::string text = uwbfuse::test::slurp(recording);
  CHECK(text.find("\"fp_rssi\":") != std::string::npos);

  // And replayed offline, the export gives the run's fixes again (per estimator, in time order).
  auto by_time = [](std::vector<uwbfuse::test::FixRow> rows) {
    std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) {
      return std::tie(a.source, a.t_us) < std::tie(b.source, b.t_us);
    });
    return rows;
  };
  const auto served = by_time(stored_fixes(db));
  const auto again = by_time(uwbfuse::test::fix_rows(uwbfuse::test::parse_csv(uwbfuse::test::slurp(replayed))));
  REQUIRE(served.size() > 20);
  REQUIRE(again.size() == served.size());
  std::size_t same_fixes = 0;
  for (std::size_t k = 0; k < served.size(); ++k)
    same_fixes += again[k].source == served[k].source && again[k].t_us == served[k].t_us &&
                  std::abs(again[k].x - served[k].x) < 1e-9 && std::abs(again[k].y - served[k].y) < 1e-9;
  CHECK(same_fixes == served.size());
}
