// The error-state RTS smoother on the reference experiment (known truth): TagEngine with a
// TagSmoother attached; the smoothed fused fixes over the stops must be more accurate than the
// forward filter's, in the IMU mode and the range-only mode, also when the recording is smoothed
// in several bounded windows.
#include <catch2/catch.hpp>
#include <Eigen/Eigenvalues>
#include <cstdio>

#include "fusion/smoother/tag_smoother.h"
#include "paper_run.h"

using namespace uwbfuse::fusion;

namespace {

struct SmoothedRun {
  testing::PaperRun forward;   // the engine's fixes as it emitted them
  testing::PaperRun smoothed;  // the same rows, fused ones replaced by the smoother's
  long windows = 0;
  long skipped = 0;
};

SmoothedRun run_smoothed(std::uint64_t seed, const TagConfig& ec, std::size_t window_bytes) {
  sim::PaperScenarioConfig sc;
  sc.seed = seed;
  sim::PaperScenario scenario(sc);
  TagEngine engine(scenario.anchors(), ec);
  smoother::TagSmoother ts(window_bytes);
  engine.set_node_sink(&ts);
  SmoothedRun run;
  sim::SimEvent ev;
  while (scenario.next(ev)) {
    FixBatch b;
    switch (ev.kind) {
      case sim::SimEvent::Kind::Truth: run.forward.truth.push_back({ev.t, ev.truth}); break;
      case sim::SimEvent::Kind::Imu: b = engine.add_imu(ev.imu); break;
      case sim::SimEvent::Kind::Ranges: b = engine.add_ranges(ev.ranges); break;
    }
    for (int i = 0; i < b.n; ++i) run.forward.fixes.push_back(b.fixes[i]);
  }
  ts.finish();
  run.smoothed.truth = run.forward.truth;
  for (const Fix& f : run.forward.fixes) {
    if (f.source == FixSource::Uwb) {
      run.smoothed.fixes.push_back(f);
      continue;
    }
    REQUIRE(!ts.ready().empty());
    REQUIRE(ts.ready().front().t == f.t);  // one smoothed fix per fused fix, in order
    run.smoothed.fixes.push_back(ts.ready().front());
    ts.ready().pop_front();
  }
  CHECK(ts.ready().empty());
  run.windows = ts.windows();
  run.skipped = ts.skipped_links();
  return run;
}

Fix last_fused(const testing::PaperRun& r) {
  for (auto it = r.fixes.rbegin(); it != r.fixes.rend(); ++it)
    if (it->source == FixSource::Fused) return *it;
  return {};
}

void check_better(const SmoothedRun& run, const char* what) {
  const auto fe = testing::stop_errors(run.forward, FixSource::Fused);
  const auto se = testing::stop_errors(run.smoothed, FixSource::Fused);
  REQUIRE(fe.size() > 1000);
  REQUIRE(se.size() == fe.size());
  const stats::ErrorSummary f = stats::summarize(fe), s = stats::summarize(se);
  std::printf("%s: forward fused mean %.2f cm max %.2f cm; smoothed mean %.2f cm max %.2f cm (n %zu, %ld window(s))\n",
              what, f.mean * 100, f.max * 100, s.mean * 100, s.max * 100, fe.size(), run.windows);
  CHECK(s.mean < f.mean);
  CHECK(s.rmse < f.rmse);
  CHECK(run.skipped == 0);
  // Smoothed position covariance <= filtered (PSD difference) at every fused fix.
  double worst = 0.0;
  for (std::size_t i = 0; i < run.forward.fixes.size(); ++i) {
    if (run.forward.fixes[i].source != FixSource::Fused) continue;
    const Mat3 d = run.forward.fixes[i].cov - run.smoothed.fixes[i].cov;
    worst = std::min(worst, Eigen::SelfAdjointEigenSolver<Mat3>(d).eigenvalues().minCoeff());
  }
  INFO("most negative eigenvalue of filtered - smoothed position covariance: " << worst << " m^2");
  // Exact for one linear map; the antenna at the fix time is mapped with each estimate's own v and
  // td (state/lever_arm.h), which the smoothing moves: (0.1 mm)^2 of slack.
  CHECK(worst > -1e-8);
  // The last fix of the interval is the filter's own.
  const Fix a = last_fused(run.forward), b = last_fused(run.smoothed);
  CHECK(a.p == b.p);
  CHECK(a.cov == b.cov);
}

}  // namespace

TEST_CASE("RTS on the paper scenario: smoothed fused fixes beat the forward EKF over the stops", "[rts][paper]") {
  const SmoothedRun run = run_smoothed(1, sim::paper_tag_config(), std::size_t{256} << 20);
  CHECK(run.windows == 1);
  check_better(run, "seed 1, IMU");
  // The UWB-only rows are untouched.
  for (std::size_t i = 0; i < run.forward.fixes.size(); ++i)
    if (run.forward.fixes[i].source == FixSource::Uwb) REQUIRE(run.smoothed.fixes[i].p == run.forward.fixes[i].p);
}

TEST_CASE("RTS on the paper scenario, range-only mode: smoothed beats the forward range-only track",
          "[rts][paper]") {
  // Without an IMU the output is the range-only track [p v c b_k] on raw ranges; the smoother
  // must model it.
  TagConfig ec = sim::paper_tag_config();
  ec.use_imu = false;
  for (std::uint64_t seed : {1u, 2u}) {
    const SmoothedRun run = run_smoothed(seed, ec, std::size_t{256} << 20);
    check_better(run, seed == 1 ? "seed 1, range-only" : "seed 2, range-only");
  }
}

TEST_CASE("RTS in bounded windows: many windows, still better, same count of fixes", "[rts][paper]") {
  // 3 MB holds about 500 IMU nodes: the ~150 s run is smoothed in several windows.
  const SmoothedRun run = run_smoothed(3, sim::paper_tag_config(), std::size_t{3} << 20);
  CHECK(run.windows > 5);
  check_better(run, "seed 3, IMU, 3 MB windows");
}
