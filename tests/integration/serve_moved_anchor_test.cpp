// The moved-anchor alarm through the real server (docs/commissioning.md): `uwbfuse simulate`
// writes a ceiling-cart recording (five coplanar anchors ranging each other at 1 Hz per pair),
// the test makes a copy in which A1 moved by (0.2, -0.2, 0) m at t = 60 s (every anchor_range
// line touching A1 from then on changed by the geometry's difference), and each recording is fed
// to a real `serve --config` as a `jsonl@file:` source. Over loopback HTTP, health and /metrics
// must show nothing for the clean recording, and for the moved one the alarm naming A1 with its
// displacement, raised about hold_s after the move.
#include <catch2/catch.hpp>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "fix_csv.h"
#include "live_probe.h"
#include "loopback_client.h"
#include "server_process.h"

using namespace std::chrono_literals;
using nlohmann::json;
using uwbfuse::test::eventually;
using uwbfuse::test::health;
using uwbfuse::test::ServerProcess;
using uwbfuse::test::TempDir;
namespace fs = std::filesystem;

namespace {

struct Xyz {
  double x, y, z;
};
double dist(const Xyz& a, const Xyz& b) { return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z)); }

constexpr double kMoveT = 60.0;                       // s
constexpr Xyz kMove{0.2, -0.2, 0.0};                  // m, 0.283 m
constexpr double kHoldS = 60.0, kWindowS = 20.0;      // the monitor's defaults

// Copies `in` to `out`, A1's anchor ranges from kMoveT on as if A1 stood kMove away; returns the
// anchors (the recording's own lines, as the configuration's).
std::map<std::string, Xyz> write_moved(const fs::path& in, const fs::path& out, bool move) {
  std::ifstream src(in);
  std::ofstream dst(out);
  std::map<std::string, Xyz> anchors;
  std::string line;
  int changed = 0;
  while (std::getline(src, line)) {
    json m = json::parse(line);
    if (m.at("type") == "anchor") anchors[m.at("id")] = {m.at("x"), m.at("y"), m.at("z")};
    if (move && m.at("type") == "anchor_range" && m.at("t").get<double>() >= kMoveT &&
        (m.at("from") == "A1" || m.at("to") == "A1")) {
      const Xyz a = anchors.at("A1");
      const Xyz b = anchors.at(m.at("from") == "A1" ? m.at("to").get<std::string>() : m.at("from").get<std::string>());
      const Xyz moved{a.x + kMove.x, a.y + kMove.y, a.z + kMove.z};
      m["d"] = std::round((m.at("d").get<double>() + dist(moved, b) - dist(a, b)) * 1000.0) / 1000.0;
      line = m.dump();
      ++changed;
    }
    dst << line << '\n';
  }
  if (move) REQUIRE(changed > 400);  // 4 pairs at 1 Hz for 140 s, less dropouts
  return anchors;
}

struct Served {
  json health;
  std::string metrics;
};

// serve --config with the recording as its one source; the state once the recording is in.
Served serve(const TempDir& dir, const std::string& name, const fs::path& recording, const std::map<std::string, Xyz>& anchors) {
  json list = json::array();
  for (const auto& [id, p] : anchors) list.push_back({{"id", id}, {"x", p.x}, {"y", p.y}, {"z", p.z}});
  const json config = {{"anchors", list},
                       {"tags", {{{"id", "T0"}}}},
                       {"anchor_monitor", {{"sigma_m", 0.05}, {"hold_s", kHoldS}}},
                       {"sources", {{{"name", "rec"}, {"parser", "jsonl"}, {"transport", "file:" + recording.string()}}}}};
  const fs::path config_file = dir.path / (name + ".json");
  std::ofstream(config_file) << config.dump(2);
  ServerProcess server("/bin/sh", uwbfuse::test::with_stderr(UWBFUSE_BIN, {"serve", "--config", config_file.string(), "--listen",
                                                                             "127.0.0.1:0", "--db", (dir.path / (name + ".db")).string()}));
  const auto listening = server.wait_for("listening on", 20s);
  INFO(server.output());
  REQUIRE(listening);
  const int port = uwbfuse::test::port_from_listening_line(*listening);
  // The recording is read at once; its last ~2048 measurements (about 19 s of it) wait in the
  // reorder buffer for the run clock, so the monitor has seen up to about t = 180 s.
  const bool in = eventually([&] {
    const json h = health(port);
    const json& t = h.at("anchor_monitor").at("t_s");
    return uwbfuse::test::source_named(h, "rec").at("state") == "finished" && t.is_number() && t.get<double>() > 170.0;
  }, 60s);
  Served s{health(port), uwbfuse::test::http_get(port, "/metrics").body};
  INFO(s.health.dump(2));
  REQUIRE(in);
  server.signal(SIGTERM);
  const auto code = server.wait(15s);
  REQUIRE(code);
  CHECK(*code == 0);
  return s;
}

bool has_line(const std::string& text, const std::string& line) { return text.find("\n" + line + "\n") != std::string::npos; }

}  // namespace

TEST_CASE("serve: a moved anchor raises the alarm in health and /metrics, naming it", "[moved_anchor]") {
  TempDir dir("uwbfuse-moved-anchor");
  const fs::path clean = dir.path / "clean.jsonl", moved = dir.path / "moved.jsonl", copy = dir.path / "clean-copy.jsonl";
  {
    ServerProcess sim(UWBFUSE_BIN, {"simulate", "--scenario", "ceiling-cart", "--seed", "3", "--duration", "200", "--imu", "off",
                                    "--out", clean.string()});
    const auto code = sim.wait(60s);
    INFO(sim.output());
    REQUIRE(code);
    REQUIRE(*code == 0);
  }
  const auto anchors = write_moved(clean, moved, true);
  write_moved(clean, copy, false);
  REQUIRE(anchors.size() == 5);

  SECTION("the clean recording: no alarm") {
    const Served s = serve(dir, "clean", copy, anchors);
    const json& a = s.health.at("anchor_monitor");
    INFO(a.dump(2));
    CHECK(s.health.at("status") == "ok");
    CHECK(a.at("state") == "ok");
    CHECK(a.at("alarm").is_null());
    CHECK(a.at("moved_anchor").is_null());
    CHECK(a.at("alarms_raised") == 0);
    CHECK(a.at("judged_pairs") == 10);
    CHECK(a.at("anchor_ranges").at("used").get<int>() > 1500);
    CHECK(a.at("anchor_ranges").at("used") == a.at("anchor_ranges").at("received"));
    CHECK(std::abs(a.at("common_bias_m").get<double>() - 0.03) < 0.015);  // the simulator's common bias
    CHECK(a.at("settings").at("hold_s") == kHoldS);
    for (const char* id : {"A0", "A1", "A2", "A3", "A4"})
      CHECK(has_line(s.metrics, std::string("uwbfuse_anchor_moved{anchor=\"") + id + "\"} 0"));
    CHECK(has_line(s.metrics, "uwbfuse_anchor_monitor_state{state=\"ok\"} 1"));
    CHECK(has_line(s.metrics, "uwbfuse_anchor_moved_alarms_total 0"));
    CHECK(s.metrics.find("uwbfuse_anchor_pair_residual_meters{pair=\"A0-A1\"} ") != std::string::npos);
    CHECK(s.metrics.find("# TYPE uwbfuse_anchor_ranges_used_total counter") != std::string::npos);
  }

  SECTION("A1 moved by 0.28 m: the alarm names A1 and its displacement") {
    const Served s = serve(dir, "moved", moved, anchors);
    const json& a = s.health.at("anchor_monitor");
    INFO(a.dump(2));
    CHECK(s.health.at("status") == "degraded");
    CHECK(a.at("state") == "alarm");
    REQUIRE(a.at("moved_anchor").is_object());
    const json& m = a.at("moved_anchor");
    CHECK(m.at("id") == "A1");
    CHECK_FALSE(m.at("ambiguous").get<bool>());
    const auto d = m.at("displacement_m");
    const double error = std::hypot(d[0].get<double>() - kMove.x, d[1].get<double>() - kMove.y, d[2].get<double>() - kMove.z);
    CHECK(error < 0.05);
    const double latency = m.at("raised_t_s").get<double>() - kMoveT;
    CHECK(latency >= kHoldS);
    CHECK(latency <= kHoldS + kWindowS + 2.0);
    const std::string text = a.at("alarm").get<std::string>();
    CHECK(text.rfind("anchor A1 appears to have moved by 0.2", 0) == 0);
    CHECK(text.find("(pairs A1-") != std::string::npos);
    CHECK(text.find("; re-survey the site (docs/commissioning.md)") != std::string::npos);
    // Only A1's pairs drift: the other pairs give the common bias.
    for (const auto& p : a.at("pairs"))
      if (p.at("pair").get<std::string>().find("A1") == std::string::npos) CHECK_FALSE(p.at("drifting").get<bool>());
    CHECK(has_line(s.metrics, "uwbfuse_anchor_moved{anchor=\"A1\"} 1"));
    for (const char* id : {"A0", "A2", "A3", "A4"})
      CHECK(has_line(s.metrics, std::string("uwbfuse_anchor_moved{anchor=\"") + id + "\"} 0"));
    CHECK(has_line(s.metrics, "uwbfuse_anchor_monitor_state{state=\"alarm\"} 1"));
    CHECK(has_line(s.metrics, "uwbfuse_anchor_moved_alarms_total 1"));
    CHECK(has_line(s.metrics, "uwbfuse_anchor_pair_drifting{pair=\"A1-A4\"} 1"));
    std::printf("moved anchor (serve): alarm %.1f s after the move, displacement error %.3f m: %s\n", latency, error, text.c_str());
  }
}
