// TagEngine end to end on the site simulator (known truth; fusion/sim/site_scenario.h), one
// range per epoch at its TDMA stamp as the server's readers make them:
// (a) ceiling cart with the IMU: 2D accuracy within the geometry's bound, 3-sigma coverage;
// (b) corridor (anchors nearly on a line): fixes Degraded, the covariance across the line
//     covers the error;
// (c) the IMU stops: the IMU filter is dropped and the range-only track keeps the fixes coming;
// (d) a burst of bad ranges: gated or down-weighted, and the position does not jump.
// Numeric gates come from the range noise and the anchors' dilution of precision at the true
// positions (computed here, independently of the engine), with the margins stated where used.
#include <catch2/catch.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "fusion/engine/tag_engine.h"
#include "fusion/multilateration/anchor_geometry.h"
#include "fusion/sim/site_scenario.h"

using namespace uwbfuse::fusion;
using sim::SiteEvent;
using sim::SiteKind;

namespace {

struct Sample {
  Fix fix;
  Vec3 truth;  // antenna at fix.t
};

struct Run {
  std::vector<Vec3> anchors;
  std::vector<Sample> fused, uwb;
  EngineCounters counters;
  double duration = 0.0;
  std::vector<std::pair<double, bool>> imu_output;  // per range epoch: t, the output was the IMU filter
  // Fraction of range epochs in [t0, t1) whose output was the IMU filter.
  double imu_output_fraction(double t0, double t1) const {
    int n = 0, k = 0;
    for (const auto& [t, on] : imu_output)
      if (t >= t0 && t < t1) {
        ++n;
        k += on;
      }
    return n ? static_cast<double>(k) / n : 0.0;
  }
};

// Hooks: `keep_imu(t)` false drops the IMU sample; `edit(ev)` may change a range event.
struct Hooks {
  std::function<bool(double)> keep_imu = [](double) { return true; };
  std::function<void(SiteEvent&)> edit = [](SiteEvent&) {};
  // Called after every range epoch with the engine (for counter snapshots).
  std::function<void(double, const TagEngine&)> after_range = [](double, const TagEngine&) {};
};

Run run(SiteKind kind, const sim::SiteScenarioConfig& sc, const TagConfig& tc, const Hooks& hooks = {}) {
  sim::SiteScenario scenario(kind, sc);
  Run out;
  out.anchors.assign(scenario.anchors().begin(), scenario.anchors().end());
  out.duration = scenario.duration();
  TagEngine engine(scenario.anchors(), tc);
  SiteEvent ev;
  while (scenario.next(ev)) {
    FixBatch b;
    if (ev.kind == SiteEvent::Kind::Imu) {
      if (!hooks.keep_imu(ev.t)) continue;
      b = engine.add_imu(ev.imu);
    } else if (ev.kind == SiteEvent::Kind::Range) {
      hooks.edit(ev);
      RangeEpoch e;
      e.t = ev.t;
      e.n = 1;
      e.ranges[0] = ev.range;
      b = engine.add_ranges(e);
      out.imu_output.emplace_back(ev.t, engine.imu_output());
      hooks.after_range(ev.t, engine);
    } else {
      continue;
    }
    for (int i = 0; i < b.n; ++i) {
      const Fix& f = b.fixes[i];
      Sample s{f, scenario.truth_at(f.t).p};
      (f.source == FixSource::Fused ? out.fused : out.uwb).push_back(s);
    }
  }
  out.counters = engine.counters();
  return out;
}

Eigen::Vector2d err2(const Sample& s) { return (s.fix.p - s.truth).head<2>(); }

// Squared 2D Mahalanobis distance of the error under the fix's covariance.
double mahalanobis2(const Sample& s) {
  const Eigen::Vector2d e = err2(s);
  const Eigen::Matrix2d C = s.fix.cov.topLeftCorner<2, 2>();
  return e.dot(C.ldlt().solve(e));
}

// Horizontal DOP at p of ranges to all anchors within reach, with the height and a common range
// offset unknown (what the ranges of one cycle can say about x, y): sqrt of the horizontal
// block's trace of (H^T H)^-1, H = [u^T 1] per anchor.
double hdop_with_offset(const std::vector<Vec3>& anchors, const Vec3& p) {
  Eigen::MatrixXd H(anchors.size(), 4);
  for (std::size_t k = 0; k < anchors.size(); ++k) {
    H.block<1, 3>(k, 0) = (p - anchors[k]).normalized().transpose();
    H(k, 3) = 1.0;
  }
  const Eigen::Matrix4d Q = (H.transpose() * H).inverse();
  return std::sqrt(Q(0, 0) + Q(1, 1));
}

double rms(const std::vector<double>& v) {
  double s = 0.0;
  for (const double x : v) s += x * x;
  return v.empty() ? 0.0 : std::sqrt(s / v.size());
}

// The ceiling cart's 2D error bound: 2 x the RMS over the fixes' true positions in [t0, t1) of
// one cycle's 2D sigma, sigma_range x HDOP (offset and height unknown). sigma_range: the
// simulator's white noise (0.025 m + 0.001 m/m) and the per-anchor offsets' spread (b_k uniform
// in [-0.02, 0.03]: 0.0144 m, unobservable from the ranges alone), unless `sigma` is given.
double ceiling_bound(const Run& r, double t0, double t1, double sigma = 0.0) {
  std::vector<double> terms;
  for (const Sample& s : r.fused) {
    if (s.fix.t < t0 || s.fix.t >= t1) continue;
    double d_mean = 0.0;
    for (const Vec3& a : r.anchors) d_mean += (s.truth - a).norm() / r.anchors.size();
    const double sr = sigma > 0.0 ? sigma : std::hypot(0.025 + 0.001 * d_mean, 0.05 / std::sqrt(12.0));
    terms.push_back(sr * hdop_with_offset(r.anchors, s.truth));
  }
  return 2.0 * rms(terms);
}
}  // namespace

TEST_CASE("ceiling cart with the IMU: accurate, and the 3-sigma ellipse covers the errors", "[tag_engine]") {
  // Six seeds of the default 120 s scenario (NLOS outliers and bursts included): a property of
  // the estimator, not of one lucky run.
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    sim::SiteScenarioConfig sc = sim::default_site_config(SiteKind::CeilingCart);
    sc.seed = seed;
    const Run r = run(SiteKind::CeilingCart, sc, TagConfig{});
    INFO("seed " << seed);
    REQUIRE(r.fused.size() > 4000);  // ~50 range epochs per second

    std::vector<double> e2;
    int covered = 0, n = 0;
    for (const Sample& s : r.fused) {
      if (s.fix.t < 5.0) continue;  // the first seconds: the bank's heading is still unresolved
      e2.push_back(err2(s).norm());
      covered += mahalanobis2(s) <= 9.0;
      ++n;
    }
    const double rmse = rms(e2);
    const double bound = ceiling_bound(r, 5.0, 1e9);
    const double coverage = static_cast<double>(covered) / n;
    INFO("2D RMSE " << rmse << " m, bound " << bound << " m; 3-sigma coverage " << coverage << "; imu_starts "
                    << r.counters.imu_starts << " imu_drops " << r.counters.imu_drops << " track_starts "
                    << r.counters.track_starts << " gated " << r.counters.ranges_gated);
    // The filters average many cycles, so their error should be below one cycle's; the bound is
    // 2x one cycle's RMS sigma, room for NLOS outliers/bursts and the moving cart's dynamics.
    CHECK(rmse < bound);
    CHECK(bound < 0.2);  // the gate itself is "small" for a room: a few cm x a DOP of ~1-2.5 (corners)
    // A 2D chi-square of 9 holds 98.9 % of a consistent filter's errors; 90 % is the requirement.
    // KNOWN FAILURE (found by this test, not fixed): seed 2 gives 0.875 over the run, with 10 s
    // stretches at 0.65-0.71: the IMU filter's horizontal covariance is about 2x (in sigma) too
    // small there (RMSE ~5 cm against a reported sigma ~2.5 cm; the error is not a constant
    // offset, so not an unobservable anchor bias). Split by the truth's motion, seed 2 covers
    // 0.95 standing but 0.82 turning or driving (RMSE 4.5 cm vs sigma 2.6 cm): the error is
    // motion-related (lever arm 0.08/0/0.20 m, IMU mounting, heading?). Seeds 1, 3-6: 0.93-0.99.
    CHECK(coverage >= 0.9);
    CHECK(r.counters.imu_starts >= 1);
    // The IMU filter is what is being tested here: it must be the output most of the time once
    // the bank has had time to resolve the heading.
    INFO("IMU output fraction after 10 s: " << r.imu_output_fraction(10.0, 1e9));
    CHECK(r.imu_output_fraction(10.0, 1e9) > 0.5);
    CHECK(r.counters.bad_epochs == 0);
    CHECK(r.counters.bad_imu == 0);
  }
}

TEST_CASE("corridor: anchors nearly on a line give Degraded fixes whose covariance covers the error across it", "[tag_engine]") {
  sim::SiteScenarioConfig sc = sim::default_site_config(SiteKind::Corridor);
  sc.duration_s = 60.0;
  const Run r = run(SiteKind::Corridor, sc, TagConfig{});
  REQUIRE(multilateration::AnchorGeometry::fit(r.anchors).collinear);
  REQUIRE(r.fused.size() > 500);
  REQUIRE(r.uwb.size() > 100);

  // The corridor runs along x (its anchors at y = 1.2 +- 4 cm, z = 2.7 +- 1.5 cm): across the
  // line are y and z.
  int degraded = 0, counted = 0, covered = 0, covered_uwb = 0, uwb_degraded = 0;
  std::vector<double> along, across;
  for (const Sample& s : r.fused) {
    if (s.fix.quality == FixQuality::Reinit) continue;
    ++counted;
    degraded += s.fix.quality == FixQuality::Degraded;
    const Eigen::Vector2d e = (s.fix.p - s.truth).tail<2>();
    const Eigen::Matrix2d C = s.fix.cov.bottomRightCorner<2, 2>();
    covered += e.dot(C.ldlt().solve(e)) <= 9.0;  // 3 sigma in 2D (98.9 % if consistent)
    along.push_back(s.fix.p.x() - s.truth.x());
    across.push_back(e.norm());
  }
  for (const Sample& s : r.uwb) {
    uwb_degraded += s.fix.quality == FixQuality::Degraded;
    const Eigen::Vector2d e = (s.fix.p - s.truth).tail<2>();
    covered_uwb += e.dot(s.fix.cov.bottomRightCorner<2, 2>().ldlt().solve(e)) <= 9.0;
  }
  const double cov_fused = static_cast<double>(covered) / counted;
  const double cov_uwb = static_cast<double>(covered_uwb) / r.uwb.size();
  INFO("fused " << counted << " degraded " << degraded << " across coverage " << cov_fused << " (uwb " << cov_uwb
                << "); RMS along " << rms(along) << " m, across " << rms(across) << " m");
  REQUIRE(counted > 500);
  CHECK(degraded == counted);                // every settled fused fix: the geometry is degenerate
  CHECK(uwb_degraded == static_cast<int>(r.uwb.size()));
  CHECK(cov_fused >= 0.9);
  CHECK(cov_uwb >= 0.9);
  // Along the line the ranges do fix the position: with the tag 1.3 m from the line and anchors
  // every 6.1 m, the nearest anchors see it at 20-60 deg off the line, an along-line DOP of
  // about 1-2 with the offset unknown; 0.03 m x 2 x 2 (margin) = 0.12 m, and 0.2 m for NLOS and
  // the walker's gait.
  CHECK(rms(along) < 0.2);
}


TEST_CASE("the IMU stops: the filter is dropped and the range-only track keeps the fixes coming", "[tag_engine]") {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    sim::SiteScenarioConfig sc = sim::default_site_config(SiteKind::CeilingCart);
    sc.seed = seed;
    INFO("seed " << seed);
    sc.duration_s = 60.0;
    const double t_stop = 30.0;
    const TagConfig tc;
    long drops_before = -1;
    Hooks h;
    h.keep_imu = [&](double t) { return t < t_stop; };
    h.after_range = [&](double t, const TagEngine& e) {
      if (t < t_stop) drops_before = e.counters().imu_drops;
    };
    const Run r = run(SiteKind::CeilingCart, sc, tc, h);
    REQUIRE(drops_before >= 0);
    INFO("imu drops before the stop " << drops_before << ", at the end " << r.counters.imu_drops
                                      << "; IMU output fraction 10-30 s " << r.imu_output_fraction(10.0, t_stop));
    // Before the stop the IMU filter was the output (otherwise the drop would prove nothing).
    CHECK(r.imu_output_fraction(10.0, t_stop) > 0.5);
    // Dropped: exactly one more drop (the IMU never comes back), and from imu_timeout after the
    // last sample (plus one range epoch, 20 ms) on, the output is the track.
    CHECK(r.counters.imu_drops == drops_before + 1);
    CHECK(r.imu_output_fraction(t_stop + tc.imu_timeout + 0.1, 1e9) == 0.0);
    // Fixes keep coming: the cart is ranged by 5 anchors at 10 Hz (50 epochs/s, 2 % dropouts);
    // every second after the drop has at least 40 fused fixes (80 % of the epochs).
    for (int sec = static_cast<int>(t_stop) + 1; sec < 59; ++sec) {
      const auto n = std::count_if(r.fused.begin(), r.fused.end(),
                                   [&](const Sample& s) { return s.fix.t >= sec && s.fix.t < sec + 1; });
      INFO("second " << sec);
      CHECK(n >= 40);
    }
    // And the range-only fixes stay accurate (same physics bound as with the IMU) and honest.
    std::vector<double> e2;
    int covered = 0;
    for (const Sample& s : r.fused)
      if (s.fix.t >= t_stop + 1.0) {
        e2.push_back(err2(s).norm());
        covered += mahalanobis2(s) <= 9.0;
      }
    // The range-only track takes every range as sigma_eff = range_sigma (+) model_sigma (0.158 m
    // by default: a white-acceleration model does not follow a real cart between ranges, see
    // TrackConfig::model_sigma), so it cannot be held to the IMU filter's few cm; one cycle's
    // sigma at sigma_eff x HDOP (the 2x of ceiling_bound halved: the track averages cycles).
    const double sigma_eff = std::hypot(tc.range_sigma, tc.track.model_sigma);
    const double bound = 0.5 * ceiling_bound(r, t_stop + 1.0, 1e9, sigma_eff);
    INFO("range-only 2D RMSE " << rms(e2) << " m, bound " << bound << " m");
    CHECK(rms(e2) < bound);
    CHECK(static_cast<double>(covered) / e2.size() >= 0.9);
  }
}

TEST_CASE("a burst of bad ranges is gated or down-weighted and the position does not jump", "[tag_engine]") {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    sim::SiteScenarioConfig sc = sim::default_site_config(SiteKind::CeilingCart);
    sc.seed = seed;
    INFO("seed " << seed);
    sc.duration_s = 45.0;
    // Clean ranges otherwise, so the counters' change is the burst's.
    sc.ranges.outlier_probability = 0.0;
    sc.ranges.burst_rate_hz = 0.0;
    const int bad_anchor = 2;
    const double t0 = 30.0, t1 = 33.0, excess = 1.5;  // 3 s, +1.5 m: someone in the way
    int burst_ranges = 0;
    EngineCounters before, after;
    Hooks h;
    h.edit = [&](SiteEvent& ev) {
      if (ev.range.anchor == bad_anchor && ev.t >= t0 && ev.t < t1) {
        ev.range.d += excess;
        ++burst_ranges;
      }
    };
    h.after_range = [&](double t, const TagEngine& e) {
      if (t < t0) before = e.counters();
      if (t < t1 + 0.5) after = e.counters();
    };
    const Run r = run(SiteKind::CeilingCart, sc, TagConfig{}, h);
    const long flagged = (after.ranges_gated + after.ranges_downweighted) - (before.ranges_gated + before.ranges_downweighted);
    INFO("burst ranges " << burst_ranges << ", gated +" << after.ranges_gated - before.ranges_gated << ", downweighted +"
                         << after.ranges_downweighted - before.ranges_downweighted << "; track starts +"
                         << after.track_starts - before.track_starts);
    REQUIRE(burst_ranges >= 25);  // 10 Hz x 3 s, less dropouts
    // Every burst range is 1.5 m = 50 sigma long: all but the first few (while the offset
    // estimate absorbs nothing yet) must be rejected or trusted less.
    CHECK(flagged >= 0.8 * burst_ranges);
    CHECK(after.track_starts == before.track_starts);  // a long burst on one anchor is not "lost"

    // The unmitigated effect, for scale: least squares with the offset and height unknown would
    // move the fix by |(H^T H)^-1 H^T e| with e = 1.5 m on the bad anchor.
    const Vec3 mid = std::find_if(r.fused.begin(), r.fused.end(), [&](const Sample& s) { return s.fix.t >= t0; })->truth;
    Eigen::MatrixXd H(r.anchors.size(), 4);
    for (std::size_t k = 0; k < r.anchors.size(); ++k) {
      H.block<1, 3>(k, 0) = (mid - r.anchors[k]).normalized().transpose();
      H(k, 3) = 1.0;
    }
    Eigen::VectorXd e = Eigen::VectorXd::Zero(r.anchors.size());
    e(bad_anchor) = excess;
    const double ls_shift = ((H.transpose() * H).ldlt().solve(H.transpose() * e)).head<2>().norm();

    // During the burst and just after, the 2D error stays within the one-cycle 3-sigma of the
    // geometry (1.5 x the 2-sigma bound of the first test), far below the unmitigated shift.
    const double bound = 1.5 * ceiling_bound(r, t0, t1 + 1.0);
    double worst = 0.0, worst_before = 0.0, worst_step = 0.0;
    const Sample* prev = nullptr;
    for (const Sample& s : r.fused) {
      if (s.fix.t >= 10.0 && s.fix.t < t0) worst_before = std::max(worst_before, err2(s).norm());
      if (s.fix.t >= t0 && s.fix.t < t1 + 1.0) {
        worst = std::max(worst, err2(s).norm());
        // Fix-to-fix, relative to the truth's own motion: a range that passes the gate moves the
        // fix by at most its gated innovation (3.3 sigma_range ~ 0.1 m); a 1.5 m one would move it
        // by up to the Kalman gain x 1.5 m.
        if (prev) worst_step = std::max(worst_step, ((s.fix.p - prev->fix.p) - (s.truth - prev->truth)).head<2>().norm());
        prev = &s;
      }
    }
    INFO("worst 2D error before " << worst_before << " m, during " << worst << " m (bound " << bound
                                  << ", unmitigated LS shift " << ls_shift << " m), worst step " << worst_step << " m");
    CHECK(bound < 0.5 * ls_shift);  // the check can tell a mitigated burst from an unmitigated one
    CHECK(worst < bound);
    CHECK(worst_step < 0.1);
  }
}
