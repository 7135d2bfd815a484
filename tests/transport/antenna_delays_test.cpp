// The antenna delays: the configuration section (antenna_delays.h) and their application in the
// fusion stage, on simulated ranges whose delays are known.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fusion/survey/antenna_delay.h"
#include "server/pipeline/antenna_delays.h"
#include "server/pipeline/fusion_stage.h"
#include "server/pipeline/live_config.h"

namespace {

using nlohmann::json;
using uwbfuse::drivers::AnchorPosition;
using uwbfuse::drivers::InterAnchorRange;
using uwbfuse::drivers::Measurement;
using uwbfuse::drivers::RangeReport;
using uwbfuse::fusion::Vec3;
using namespace uwbfuse::pipeline;

std::string parse_error(const json& doc) {
  try {
    parse_antenna_delays(doc, "site.json: antenna_delays", "config");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

const std::vector<AnchorPosition> kAnchors = {
    {"A0", {0, 0, 2.5}}, {"A1", {6, 0, 2.4}}, {"A2", {6, 5, 2.6}}, {"A3", {0, 5, 2.45}}};
// Unequal delays on purpose: a common bias would be absorbed by the monitor's bias term.
const std::vector<double> kAnchorDelay = {0.05, -0.03, 0.12, 0.0};
constexpr double kTagDelay = 0.25;

AntennaDelays known_delays() {
  AntennaDelays d;
  for (std::size_t i = 0; i < kAnchors.size(); ++i) d.anchors[kAnchors[i].id] = {kAnchorDelay[i], 0.002, "test"};
  d.tags["T0"] = {kTagDelay, 0.003, "test"};
  return d;
}

// Noise-free ranges from `p` to every anchor, each long by its anchor's and the tag's delay.
RangeReport delayed_ranges(double t, const Vec3& p) {
  RangeReport r;
  r.t = t;
  r.tag = "T0";
  for (std::size_t k = 0; k < kAnchors.size(); ++k)
    r.ranges[r.n++] = {kAnchors[k].id, (kAnchors[k].p - p).norm() + kAnchorDelay[k] + kTagDelay};
  return r;
}

// The stage's last UWB-only fix after 5 s of a tag standing at `p`.
Vec3 last_uwb_fix(FusionStage& stage, const Vec3& p) {
  for (const auto& a : kAnchors) stage.feed(Measurement{a}, [](auto&&...) {});
  Vec3 last = Vec3::Constant(NAN);
  for (int i = 0; i < 50; ++i)
    stage.feed(Measurement{delayed_ranges(0.1 * i, p)}, [&](const std::string&, const uwbfuse::fusion::Fix& f) {
      if (f.source == uwbfuse::fusion::FixSource::Uwb) last = f.p;
    });
  return last;
}

}  // namespace

TEST_CASE("antenna_delays: delta_m or ticks, written back with cm and ticks", "[pipeline]") {
  const auto d = parse_antenna_delays(json::parse(R"({"anchors": {"A0": {"delta_m": 0.031, "sigma_m": 0.004}},
                                                      "tags": {"T0": {"ticks": 64}}})"),
                                      "antenna_delays", "config");
  REQUIRE(d.anchors.count("A0"));
  CHECK(d.anchors.at("A0").delta_m == 0.031);
  CHECK(d.anchors.at("A0").sigma_m == 0.004);
  CHECK(d.anchors.at("A0").source == "config");
  CHECK(d.tags.at("T0").delta_m == Approx(64 * uwbfuse::fusion::survey::kDw1000TickMetres));
  CHECK(d.tags.at("T0").delta_m == Approx(0.3002).margin(1e-4));  // 64 x 4.69 mm
  const json out = to_json(d);
  CHECK(out["anchors"]["A0"]["delta_cm"] == 3.1);
  CHECK(out["anchors"]["A0"]["ticks"].get<double>() == Approx(6.61).margin(0.01));
  CHECK(out["tags"]["T0"]["ticks"].get<double>() == Approx(64).margin(0.01));
  // What to_json writes reads back the same (GET's answer can be PUT, a written SITE.json loaded).
  const auto again = parse_antenna_delays(out, "antenna_delays", "other");
  CHECK(again.anchors.at("A0").delta_m == 0.031);
  CHECK(again.anchors.at("A0").source == "config");
  CHECK(again.tags.at("T0").delta_m == Approx(d.tags.at("T0").delta_m).margin(1e-6));
}

TEST_CASE("antenna_delays: bad input named, with what to do", "[pipeline]") {
  CHECK_THAT(parse_error(json::parse(R"({"anchors": {"A0": {"delta_m": 0.031, "ticks": 20}}})")),
             Catch::Contains("antenna_delays.anchors.A0.ticks: contradicts delta_m") && Catch::Contains("give one of the two"));
  CHECK(parse_error(json::parse(R"({"anchors": {"A0": {"delta_m": 0.0305, "ticks": 6.5}}})")).empty());  // agree
  CHECK_THAT(parse_error(json::parse(R"({"anchors": {"A0": {"sigma_m": 0.01}}})")),
             Catch::Contains("antenna_delays.anchors.A0: give the delay as delta_m (m) or ticks"));
  CHECK_THAT(parse_error(json::parse(R"({"anchors": {"A0": {"delta_m": 31}}})")),
             Catch::Contains("anchors.A0.delta_m: must be from -10 to 10"));
  CHECK_THAT(parse_error(json::parse(R"({"anchors": {"A0": {"delta_m": 0.01, "sigma_m": -1}}})")),
             Catch::Contains("A0.sigma_m: must be from 0 to 1"));
  CHECK_THAT(parse_error(json::parse(R"({"anchors": {"A0": {"delay": 0.01}}})")),
             Catch::Contains("A0.delay: unknown field"));
  CHECK_THAT(parse_error(json::parse(R"({"anchor": {}})")), Catch::Contains("antenna_delays.anchor: unknown field"));
  CHECK_THAT(parse_error(json::parse(R"({"tags": [1]})")), Catch::Contains("antenna_delays.tags: expected an object"));
  CHECK_THAT(parse_error(json::parse(R"({"tags": {"T 0": {"delta_m": 0}}})")), Catch::Contains("printable characters"));
  CHECK_THAT(parse_error(json::parse(R"({"tags": {"T0": {"delta_m": "0.1"}}})")),
             Catch::Contains("T0.delta_m: expected a number, got string"));
}

TEST_CASE("antenna_delays: the configuration file's section, read and written back", "[pipeline]") {
  json doc = {{"anchors", json::array({{{"id", "A0"}, {"x", 0}, {"y", 0}, {"z", 1}}})},
              {"antenna_delays", {{"anchors", {{"A0", {{"delta_m", 0.02}}}}}}}};
  const LiveConfig c = parse_live_config(doc, "site.json");
  CHECK(c.antenna_delays.anchors.at("A0").delta_m == 0.02);
  CHECK(parse_live_config(to_json(c), "again").antenna_delays.anchors.at("A0").delta_m == 0.02);
  doc["antenna_delays"] = {{"anchors", {{"A0", {{"ticks", 1e9}}}}}};
  CHECK_THROWS_WITH(parse_live_config(doc, "site.json"), Catch::Contains("site.json: antenna_delays.anchors.A0.ticks: must be from"));
}

TEST_CASE("FusionStage: a tag's ranges come out corrected by the anchor's and the tag's delays", "[pipeline]") {
  const Vec3 truth{2.0, 1.5, 1.0};
  FusionStage raw, corrected;
  corrected.set_antenna_delays(known_delays());
  const Vec3 off = last_uwb_fix(raw, truth);
  const Vec3 on = last_uwb_fix(corrected, truth);
  REQUIRE(on.allFinite());
  INFO("uncorrected error " << (off - truth).norm() << " m, corrected " << (on - truth).norm() << " m");
  CHECK((on - truth).norm() < 0.005);   // noise-free ranges: the corrected fix is the point
  CHECK((off - truth).norm() > 0.05);   // the same ranges uncorrected are not

  // Changed live: only the changed tag's engine restarts, and the next ranges use the new delay.
  AntennaDelays none;
  none.anchors = known_delays().anchors;
  corrected.set_antenna_delays(none);
  CHECK(corrected.antenna_delays().tags.empty());
  Vec3 after = Vec3::Constant(NAN);
  corrected.feed(Measurement{delayed_ranges(6.0, truth)}, [&](const std::string&, const uwbfuse::fusion::Fix& f) {
    if (f.source == uwbfuse::fusion::FixSource::Uwb) after = f.p;
  });
  REQUIRE(after.allFinite());
  CHECK((after - truth).norm() > 0.05);  // the tag's 25 cm are no longer subtracted
}

TEST_CASE("FusionStage: the moved-anchor monitor does not alarm on delayed anchors once their delays apply", "[pipeline]") {
  uwbfuse::fusion::survey::MovedAnchorConfig mc;
  mc.sigma_m = 0.01;
  mc.sigma_floor_m = 0.005;
  mc.hold_s = 5;
  mc.window_s = 5;
  auto run = [&](FusionStage& stage) {
    stage.set_anchor_monitor(mc);
    for (const auto& a : kAnchors) stage.feed(Measurement{a}, [](auto&&...) {});
    for (int step = 0; step < 300; ++step)  // 30 s of every pair at 10 Hz, noise-free, delayed
      for (std::size_t i = 0; i < kAnchors.size(); ++i)
        for (std::size_t j = i + 1; j < kAnchors.size(); ++j)
          stage.feed(Measurement{InterAnchorRange{0.1 * step, kAnchors[i].id, kAnchors[j].id,
                                                  (kAnchors[i].p - kAnchors[j].p).norm() + kAnchorDelay[i] + kAnchorDelay[j]}},
                     [](auto&&...) {});
    return stage.anchor_range_counters();
  };
  FusionStage raw, corrected;
  corrected.set_antenna_delays(known_delays());
  CHECK(run(raw).alarms_raised >= 1);  // unequal delays look like moved anchors
  const AnchorRangeCounters c = run(corrected);
  CHECK(c.used == 300 * 6);
  CHECK(c.alarms_raised == 0);
  CHECK(corrected.anchor_monitor().status().state == uwbfuse::fusion::survey::MonitorState::Ok);
}
