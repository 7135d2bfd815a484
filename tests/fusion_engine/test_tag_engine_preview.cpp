// TagEngine::preview_ranges: the provisional fix of a range epoch that arrives before the IMU
// samples up to its time (a gateway batching them per 100 ms). Checked against the engine's own
// time-ordered fixes and the simulator's truth.
#include <catch2/catch.hpp>

#include <cmath>
#include <deque>
#include <vector>

#include "fusion/engine/tag_engine.h"
#include "fusion/sim/site_scenario.h"

using namespace uwbfuse::fusion;
using sim::SiteEvent;
using sim::SiteKind;

namespace {

RangeEpoch epoch_of(const SiteEvent& ev) {
  RangeEpoch e;
  e.t = ev.t;
  e.n = 1;
  e.ranges[0] = ev.range;
  return e;
}

struct Pair {
  Fix preview;  // made on the range's arrival
  Fix fix;      // the time-ordered fix of the same epoch
  Vec3 truth;
};

// Runs `kind` (seed 1) through one engine. The IMU samples reach the engine in batches: a sample
// at t arrives with its batch at the next multiple of `batch_s` (0: each sample at once). Every
// range arrives at its own time: it is previewed then, and fed once the IMU up to its time is in.
std::vector<Pair> run_batched(SiteKind kind, const TagConfig& tc, double batch_s) {
  sim::SiteScenarioConfig sc = sim::default_site_config(kind);
  sc.seed = 1;
  sim::SiteScenario scenario(kind, sc);
  TagEngine engine(scenario.anchors(), tc);
  std::deque<ImuSample> in_flight;  // sampled, not yet delivered
  std::vector<Pair> out;
  SiteEvent ev;
  while (scenario.next(ev)) {
    if (ev.kind == SiteEvent::Kind::Imu) {
      in_flight.push_back(ev.imu);
      if (batch_s <= 0.0) {
        engine.add_imu(ev.imu);
        in_flight.clear();
      }
      continue;
    }
    if (ev.kind != SiteEvent::Kind::Range) continue;
    // The batches whose end has passed arrive before this range.
    if (batch_s > 0.0) {
      const double boundary = std::floor(ev.t / batch_s) * batch_s;
      while (!in_flight.empty() && in_flight.front().t <= boundary) {
        engine.add_imu(in_flight.front());
        in_flight.pop_front();
      }
    }
    const RangeEpoch e = epoch_of(ev);
    const std::optional<Fix> preview = engine.preview_ranges(e);
    // The time-ordered path: the rest of the IMU up to the range first.
    while (!in_flight.empty() && in_flight.front().t <= ev.t) {
      engine.add_imu(in_flight.front());
      in_flight.pop_front();
    }
    const FixBatch b = engine.add_ranges(e);
    for (int i = 0; i < b.n; ++i)
      if (b.fixes[i].source == FixSource::Fused && preview)
        out.push_back({*preview, b.fixes[i], scenario.truth_at(ev.t).p});
  }
  return out;
}

double horizontal_error(const Fix& f, const Vec3& truth) { return (f.p - truth).head<2>().norm(); }

bool covered(const Fix& f, const Vec3& truth) {
  const Eigen::Vector2d e = (f.p - truth).head<2>();
  return e.dot(f.cov.topLeftCorner<2, 2>().ldlt().solve(e)) <= 9.0;
}

}  // namespace

TEST_CASE("a preview changes nothing: the engine's fixes are the same with and without previews", "[tag_engine][preview]") {
  const SiteKind kind = SiteKind::CeilingCart;
  sim::SiteScenarioConfig sc = sim::default_site_config(kind);
  sc.seed = 2;
  sim::SiteScenario scenario(kind, sc);
  TagEngine plain(scenario.anchors(), TagConfig{}), previewed(scenario.anchors(), TagConfig{});
  SiteEvent ev;
  int fixes = 0, previews = 0, differ = 0;
  while (scenario.next(ev)) {
    FixBatch a, b;
    if (ev.kind == SiteEvent::Kind::Imu) {
      a = plain.add_imu(ev.imu);
      b = previewed.add_imu(ev.imu);
    } else if (ev.kind == SiteEvent::Kind::Range) {
      const RangeEpoch e = epoch_of(ev);
      previews += previewed.preview_ranges(e).has_value();
      a = plain.add_ranges(e);
      b = previewed.add_ranges(e);
    } else {
      continue;
    }
    REQUIRE(a.n == b.n);
    for (int i = 0; i < a.n; ++i) {
      ++fixes;
      differ += !(a.fixes[i].p == b.fixes[i].p && a.fixes[i].cov == b.fixes[i].cov && a.fixes[i].quality == b.fixes[i].quality);
    }
  }
  INFO(fixes << " fixes, " << previews << " previews");
  CHECK(fixes > 4000);
  CHECK(previews > 2000);
  CHECK(differ == 0);
}

TEST_CASE("with every IMU sample in, the preview is the epoch's own fix", "[tag_engine][preview]") {
  for (const bool imu : {true, false}) {
    TagConfig tc;
    tc.use_imu = imu;
    const std::vector<Pair> pairs = run_batched(SiteKind::CeilingCart, tc, 0.0);
    int same = 0;
    for (const Pair& p : pairs) same += (p.preview.p - p.fix.p).norm() < 1e-9 && (p.preview.cov - p.fix.cov).norm() < 1e-12;
    INFO((imu ? "IMU filter" : "range-only track") << ": " << same << " of " << pairs.size() << " previews equal their fix");
    REQUIRE(pairs.size() > 4000);
    // What the preview leaves out acts only now and then: the bank choosing another heading, a
    // mirror or integrity decision, a new anchor's bias state.
    CHECK(same >= 0.95 * pairs.size());
  }
}

TEST_CASE("IMU batched per 100 ms: the provisional fix is nearly as good as the time-ordered one, and honest",
          "[tag_engine][preview]") {
  const std::vector<Pair> pairs = run_batched(SiteKind::CeilingCart, TagConfig{}, 0.1);
  REQUIRE(pairs.size() > 4000);
  double se_preview = 0.0, se_fix = 0.0, max_gap = 0.0;
  int covered_preview = 0, n = 0;
  for (const Pair& p : pairs) {
    if (p.fix.t < 5.0) continue;  // the bank's heading is still being resolved
    se_preview += std::pow(horizontal_error(p.preview, p.truth), 2);
    se_fix += std::pow(horizontal_error(p.fix, p.truth), 2);
    covered_preview += covered(p.preview, p.truth);
    max_gap = std::max(max_gap, (p.preview.p - p.fix.p).head<2>().norm());
    ++n;
  }
  const double rmse_preview = std::sqrt(se_preview / n), rmse_fix = std::sqrt(se_fix / n);
  INFO("2D RMSE preview " << rmse_preview << " m, time-ordered " << rmse_fix << " m; preview 3-sigma coverage "
                          << static_cast<double>(covered_preview) / n << "; largest preview-to-fix gap " << max_gap << " m");
  // Holding the last sample over at most 100 ms moves a cart by millimetres (0.5 x ~1 m/s^2 x
  // (0.1 s)^2 = 5 mm): the preview must stay close to the time-ordered fix.
  CHECK(rmse_preview < rmse_fix + 0.01);
  CHECK(static_cast<double>(covered_preview) / n >= 0.9);
  CHECK(max_gap < 0.2);
}

TEST_CASE("no preview before the first fused fix, or for an epoch not newer than the last", "[tag_engine][preview]") {
  const SiteKind kind = SiteKind::CeilingCart;
  sim::SiteScenario scenario(kind, sim::default_site_config(kind));
  TagEngine engine(scenario.anchors(), TagConfig{});
  SiteEvent ev;
  bool fused_yet = false;
  RangeEpoch last{};
  while (scenario.next(ev) && ev.t < 20.0) {
    if (ev.kind == SiteEvent::Kind::Imu) {
      engine.add_imu(ev.imu);
    } else if (ev.kind == SiteEvent::Kind::Range) {
      const RangeEpoch e = epoch_of(ev);
      if (!fused_yet) CHECK_FALSE(engine.preview_ranges(e).has_value());
      const FixBatch b = engine.add_ranges(e);
      for (int i = 0; i < b.n; ++i) fused_yet = fused_yet || b.fixes[i].source == FixSource::Fused;
      last = e;
    }
  }
  REQUIRE(fused_yet);
  CHECK_FALSE(engine.preview_ranges(last).has_value());  // the same epoch again
  RangeEpoch next = last;
  next.t += 0.02;
  CHECK(engine.preview_ranges(next).has_value());
}
