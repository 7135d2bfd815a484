#pragma once
// Test helper: runs PaperScenario through TagEngine and scores the fixes exactly as
// /work/shared/tools/score-fixes.py --stops does (truth linearly interpolated at the fix time;
// scored only where both neighbouring truth samples are within 1 mm; gaps > 0.5 s skipped).
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "fusion/engine/tag_engine.h"
#include "fusion/sim/paper_scenario.h"
#include "fusion/sim/paper_setup.h"
#include "fusion/stats/error_stats.h"

namespace uwbfuse::fusion::testing {

struct TruthSample {
  double t;
  Vec3 p;
};

struct PaperRun {
  std::vector<TruthSample> truth;
  std::vector<Fix> fixes;
  EngineCounters counters;
  double true_range_offset = 0.0;    // m, the scenario's common tag offset c
  RangeOffsetEstimate range_offset;  // the engine's estimate at the end of the run
};

// Runs the scenario to its end, or up to simulated time `until` (s).
inline PaperRun run_paper(const sim::PaperScenarioConfig& sc, const TagConfig& ec,
                          double until = std::numeric_limits<double>::infinity()) {
  sim::PaperScenario scenario(sc);
  TagEngine engine(scenario.anchors(), ec);
  PaperRun run;
  sim::SimEvent ev;
  while (scenario.next(ev) && ev.t <= until) {
    FixBatch b;
    switch (ev.kind) {
      case sim::SimEvent::Kind::Truth: run.truth.push_back({ev.t, ev.truth}); break;
      case sim::SimEvent::Kind::Imu: b = engine.add_imu(ev.imu); break;
      case sim::SimEvent::Kind::Ranges: b = engine.add_ranges(ev.ranges); break;
    }
    for (int i = 0; i < b.n; ++i) run.fixes.push_back(b.fixes[i]);
  }
  run.counters = engine.counters();
  run.true_range_offset = scenario.common_range_offset();
  run.range_offset = engine.range_offset();
  return run;
}

// When the vehicle first leaves the first reference point (s): the end of the first stop.
inline double first_departure(const sim::PaperScenarioConfig& sc) {
  sim::PaperScenario scenario(sc);
  const Vec3 first = scenario.reference_points()[0];
  sim::SimEvent ev;
  while (scenario.next(ev))
    if (ev.kind == sim::SimEvent::Kind::Truth && (ev.truth - first).norm() > 1e-3) return ev.t;
  return scenario.duration();
}

// The truth at time t (s), linearly interpolated; t inside the recorded truth.
inline Vec3 truth_at(const PaperRun& run, double t) {
  const auto& tr = run.truth;
  auto it = std::lower_bound(tr.begin(), tr.end(), t,
                             [](const TruthSample& s, double x) { return s.t < x; });
  std::size_t i = std::clamp<std::size_t>(static_cast<std::size_t>(it - tr.begin()), 1, tr.size() - 1);
  const TruthSample& p = tr[i - 1];
  const TruthSample& q = tr[i];
  const double w = q.t == p.t ? 0.0 : std::clamp((t - p.t) / (q.t - p.t), 0.0, 1.0);
  return p.p + w * (q.p - p.p);
}

// 2D errors (m) of the fixes of one source while the truth stands still.
// Horizontal errors (m) of `src`'s fixes; `stops_only`: only where the truth stands still (the
// scorer's --stops), else along the whole path, turns and drives included.
inline std::vector<double> fix_errors(const PaperRun& run, FixSource src, bool stops_only, double max_gap = 0.5) {
  std::vector<double> errs;
  const auto& tr = run.truth;
  if (tr.size() < 2) return errs;
  for (const Fix& f : run.fixes) {
    if (f.source != src || f.t < tr.front().t || f.t > tr.back().t) continue;
    auto it = std::lower_bound(tr.begin(), tr.end(), f.t,
                               [](const TruthSample& s, double t) { return s.t < t; });
    std::size_t i = std::clamp<std::size_t>(static_cast<std::size_t>(it - tr.begin()), 1, tr.size() - 1);
    const TruthSample& p = tr[i - 1];
    const TruthSample& q = tr[i];
    if (q.t - p.t > max_gap) continue;
    if (stops_only && (q.p - p.p).norm() >= 1e-3) continue;
    const double w = q.t == p.t ? 0.0 : (f.t - p.t) / (q.t - p.t);
    const Vec3 g = p.p + w * (q.p - p.p);
    errs.push_back((f.p - g).head<2>().norm());
  }
  return errs;
}

inline std::vector<double> stop_errors(const PaperRun& run, FixSource src, double max_gap = 0.5) {
  return fix_errors(run, src, true, max_gap);
}

}  // namespace uwbfuse::fusion::testing
