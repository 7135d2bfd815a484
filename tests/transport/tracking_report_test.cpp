// The tag and anchor lists' numbers (GET /api/v1/tracking): the fusion stage's per-tag and
// per-anchor range tallies, on noise-free simulated ranges with one anchor blocked (NLOS) part of
// the time, and the snapshot's "last seen" stamps.
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/obs/health_json.h"
#include "server/obs/prometheus_text.h"
#include "server/pipeline/engine_metrics.h"
#include "server/pipeline/fusion_stage.h"
#include "server/pipeline/tracking_report.h"

namespace {

using uwbfuse::drivers::AnchorPosition;
using uwbfuse::drivers::Measurement;
using uwbfuse::drivers::RangeReport;
using uwbfuse::fusion::Vec3;
namespace fusion = uwbfuse::fusion;
using namespace uwbfuse::pipeline;

const std::vector<AnchorPosition> kAnchors = {
    {"A0", {0, 0, 2.5}}, {"A1", {6, 0, 2.4}}, {"A2", {6, 5, 2.6}}, {"A3", {0, 5, 0.5}}, {"A4", {3, -1, 1.5}}};
constexpr double kOffset = 0.06;  // m, the tag's common range offset (its antenna delay)
const Vec3 kTag{2.0, 2.5, 1.0};

// Every anchor's range from the standing tag, long by kOffset; A2's also by `nlos` m.
RangeReport ranges(double t, double nlos) {
  RangeReport r;
  r.t = t;
  r.tag = "T0";
  for (const auto& a : kAnchors) r.ranges[r.n++] = {a.id, (a.p - kTag).norm() + kOffset + (a.id == "A2" ? nlos : 0.0)};
  return r;
}

void feed(FusionStage& stage, int epochs, double t0, bool blocked) {
  for (int i = 0; i < epochs; ++i)
    stage.feed(Measurement{ranges(t0 + 0.1 * i, blocked && i % 2 ? 1.5 : 0.0)}, [](auto&&...) {});
}

}  // namespace

TEST_CASE("tracking: ranges and rejected ranges per tag and anchor; the tag's range offset", "[pipeline]") {
  FusionStage stage;
  for (const auto& a : kAnchors) stage.feed(Measurement{a}, [](auto&&...) {});
  feed(stage, 100, 0.0, false);  // 10 s in the clear: the track settles
  feed(stage, 100, 10.0, true);  // then A2 is 1.5 m long on every other epoch
  const auto tags = stage.tag_tracking();
  REQUIRE(tags.size() == 1);
  const TagTracking& t = tags[0];
  CHECK(t.tag == "T0");
  CHECK(t.ranges.ranges == 200 * kAnchors.size());
  CHECK(t.ranges.last_t == Approx(19.9));
  REQUIRE(t.offset.estimated);
  CHECK(t.offset.c == Approx(kOffset).margin(0.03));
  CHECK(t.offset.sigma > 0.0);

  const auto anchors = stage.anchor_tracking();
  REQUIRE(anchors.size() == kAnchors.size());
  std::uint64_t rejected = 0;
  for (std::size_t k = 0; k < anchors.size(); ++k) {
    INFO(anchors[k].id << " rejected " << anchors[k].ranges.rejected);
    CHECK(anchors[k].id == kAnchors[k].id);
    CHECK(anchors[k].configured);
    CHECK(anchors[k].ranges.ranges == 200);
    rejected += anchors[k].ranges.rejected;
    if (anchors[k].id == "A2") CHECK(anchors[k].ranges.rejected >= 25);  // most of its 50 long ranges
    else CHECK(anchors[k].ranges.rejected <= 5);
  }
  CHECK(t.ranges.rejected == rejected);

  // New anchors restart the engines; the tallies go on by id, and a replaced anchor is listed last.
  auto moved = kAnchors;
  moved.pop_back();
  stage.set_anchors(moved);
  feed(stage, 10, 20.0, false);
  const auto after = stage.anchor_tracking();
  REQUIRE(after.size() == kAnchors.size());
  CHECK(after[0].ranges.ranges == 210);
  CHECK(after.back().id == "A4");
  CHECK_FALSE(after.back().configured);
  CHECK(after.back().ranges.ranges == 200);
  CHECK(stage.tag_tracking()[0].ranges.rejected >= rejected);
}

TEST_CASE("tracking: last_ts stays while the counts stand still; the JSON body", "[pipeline]") {
  FusionStage stage;
  for (const auto& a : kAnchors) stage.feed(Measurement{a}, [](auto&&...) {});
  TrackingSnapshot s0 = snapshot_tracking(stage, {}, 1000);
  CHECK(s0.tags.empty());
  CHECK(s0.anchors[0].last_ts == 0);  // configured, never ranged
  feed(stage, 20, 0.0, false);
  const TrackingSnapshot s1 = snapshot_tracking(stage, s0, 2000);
  CHECK(s1.tags[0].last_ts == 2000);
  CHECK(s1.anchors[0].last_ts == 2000);
  const TrackingSnapshot s2 = snapshot_tracking(stage, s1, 3000);  // nothing new arrived
  CHECK(s2.tags[0].last_ts == 2000);
  CHECK(s2.anchors[0].last_ts == 2000);

  const nlohmann::json j = tracking_json(s2, 3100);
  CHECK(j["now_ts"] == 3100);
  CHECK(j["snapshot_ts"] == 3000);
  CHECK(j["tags_omitted"] == 0);
  CHECK(j["tags"][0]["tag"] == "T0");
  CHECK(j["tags"][0]["ranges"] == 20 * kAnchors.size());
  CHECK(j["tags"][0]["last_ts"] == 2000);
  CHECK(j["tags"][0]["range_offset_m"].is_number());
  CHECK(j["anchors"].size() == kAnchors.size());
  CHECK(j["anchors"][0]["rejected_share"] == 0.0);
  const nlohmann::json empty = tracking_json(s0, 1000);
  CHECK(empty["anchors"][0]["rejected_share"].is_null());
  CHECK(empty["anchors"][0]["last_t_s"].is_null());
  CHECK(empty["anchors"][0]["last_ts"].is_null());
}

TEST_CASE("engines: counts go on over engine restarts; c, its sigma and the biases as metrics and health",
          "[pipeline]") {
  FusionStage stage;
  for (const auto& a : kAnchors) stage.feed(Measurement{a}, [](auto&&...) {});
  feed(stage, 100, 0.0, false);
  feed(stage, 100, 10.0, true);  // A2 1.5 m long on every other epoch: gated
  const fusion::EngineCounters before = stage.tag_tracking().at(0).engine;
  CHECK(before.ranges_gated > 0);
  CHECK(before.track_starts >= 1);
  // New anchors (the same set) restart the engine: its counts are kept, not lost.
  stage.set_anchors(kAnchors);
  CHECK(stage.tag_tracking().at(0).engine.ranges_gated == before.ranges_gated);
  feed(stage, 100, 20.0, true);
  const TagTracking t = stage.tag_tracking().at(0);
  CHECK(t.engine.ranges_gated > before.ranges_gated);
  CHECK(t.engine.track_starts > before.track_starts);  // the new engine started its own track
  REQUIRE(!t.biases.empty());
  for (const AnchorBias& b : t.biases) {
    CHECK((b.anchor == "A0" || b.anchor == "A1" || b.anchor == "A2" || b.anchor == "A3" || b.anchor == "A4"));
    CHECK(b.sigma > 0.0);
  }

  TrackingSnapshot snap;
  snap.tags.push_back({t, 0});
  uwbfuse::obs::Samples s;
  collect_engines(snap, s);
  nlohmann::json doc = nlohmann::json::object();
  uwbfuse::obs::put_health(doc, s);
  REQUIRE(doc["engines"].size() == 1);
  const auto& e = doc["engines"][0];
  CHECK(e["tag"] == "T0");
  CHECK(e["ranges_gated"] == t.engine.ranges_gated);
  CHECK(e["range_offset_m"].get<double>() == t.offset.c);
  CHECK(e["range_offset_sigma_m"].get<double>() == t.offset.sigma);
  CHECK(e["anchor_biases"].size() == t.biases.size());
  const std::string text = uwbfuse::obs::prometheus_text(s);
  CHECK(text.find("uwbfuse_engine_ranges_gated_total{tag=\"T0\"} " + std::to_string(t.engine.ranges_gated) + "\n") !=
        std::string::npos);
  CHECK(text.find("uwbfuse_engine_anchor_bias_meters{tag=\"T0\",anchor=\"" + t.biases[0].anchor + "\"}") != std::string::npos);
}
