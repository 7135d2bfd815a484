// The optional per-anchor range biases b_k of the IMU EKF (ImuEkfConfig::anchor_biases,
// TagConfig::estimate_anchor_biases): the augmented range Jacobian against finite differences,
// the off (or unexcited) path bit for bit the 16-state filter's, and a simulation with known
// biases on four anchors in which the b_k are found and the fused fix beats the filter without them.
#include <catch2/catch.hpp>
#include <cmath>
#include <numeric>
#include <span>
#include <vector>

#include "fusion/ekf/imu_ekf.h"
#include "fusion/ekf/update/updater_range.h"
#include "fusion/engine/tag_engine.h"
#include "fusion/sim/paper_scenario.h"
#include "fusion/sim/random.h"
#include "fusion/stats/error_stats.h"
#include "paper_run.h"

using namespace uwbfuse::fusion;
using namespace uwbfuse::fusion::ekf;

namespace {

Vec3 rvec(sim::Rng& r, double s) { return Vec3(r.normal(), r.normal(), r.normal()) * s; }

// The largest difference between two filters' states: error state of one against the other,
// and their covariances (relative to P's largest entry).
double state_gap(const State& a, const State& b) {
  return std::max(difference(a.x, b.x).cwiseAbs().maxCoeff(), (a.P - b.P).cwiseAbs().maxCoeff() / a.P.cwiseAbs().maxCoeff());
}

}  // namespace

TEST_CASE("the augmented range Jacobian [H e_k] matches finite differences of |p + R l - a_k| + c + b_k",
          "[ekf][anchor-bias]") {
  sim::Rng r(29);
  const Vec3 anchor(1.2, 1.2, 0.3), lever(0.12, -0.04, 0.06);
  const double eps = 1e-6;
  for (int trial = 0; trial < 5; ++trial) {
    Nominal x;
    x.p = rvec(r, 1.0);
    x.q = quat_exp(rvec(r, 1.0));
    x.c = 0.1 * r.normal();
    BiasVec b;
    for (int k = 0; k < kMaxAnchors; ++k) b(k) = 0.05 * r.normal();
    const int index = trial % 4;
    // Independent model: the antenna at p + R l with R as a matrix, plus c and anchor k's b_k.
    auto h = [&](const Nominal& y, const BiasVec& by) {
      return (y.p + y.q.toRotationMatrix() * lever - anchor).norm() + y.c + by(index);
    };
    const Eigen::Matrix<double, 1, kAug> H = range_jacobian_biased(x, anchor, index, lever);
    for (int j = 0; j < kAug; ++j) {
      Nominal xp = x, xm = x;
      BiasVec bp = b, bm = b;
      if (j < kErr) {
        ErrVec d = ErrVec::Zero();
        d(j) = eps;
        inject(xp, d);
        inject(xm, -d);
      } else {
        bp(j - kErr) += eps;
        bm(j - kErr) -= eps;
      }
      CHECK(H(0, j) == Approx((h(xp, bp) - h(xm, bm)) / (2 * eps)).margin(1e-8));
    }
    CHECK(H(0, kErr + index) == 1.0);  // the range sees its own anchor's bias only
  }
}

TEST_CASE("biases on but not excited: the 16-state filter is the one without them, to rounding",
          "[ekf][anchor-bias]") {
  // Filter b has bias states, but its ranges come without an anchor index (no b_k in their
  // model): its cross block stays zero, so every update on the augmented covariance must give
  // the 16-state update (the extra terms are exact zeros; only the order of the sums differs,
  // 24 against 16 terms). Any mix-up of the blocks, or a propagation that leaks into P, shows
  // up here. (With the biases off, n = 0, kalman_update takes the 16-state code unchanged.)
  ImuEkfConfig cfg;
  cfg.lever_arm = Vec3(0.1, 0.0, 0.05);
  ImuEkfConfig cfg_b = cfg;
  cfg_b.anchor_biases = 4;
  const std::vector<Vec3> anchors = {{0.0, 0.0, 0.3}, {1.2, 0.0, 0.3}, {0.0, 1.2, 0.3}, {1.2, 1.2, 0.3}};
  const Vec3 p0(0.5, 0.6, 0.3);
  const Mat3 cov = Mat3::Identity() * 0.01;
  const Quat q0(Eigen::AngleAxisd(0.3, Vec3::UnitZ()));
  ImuEkf a, b;
  a.initialise(0.0, p0, cov, q0, Vec3::Zero(), cfg, Vec3(0.5, 0.4, 0.0));
  b.initialise(0.0, p0, cov, q0, Vec3::Zero(), cfg_b, Vec3(0.5, 0.4, 0.0));
  REQUIRE(b.anchor_biases().n == 4);
  REQUIRE(a.anchor_biases().n == 0);
  sim::Rng r(5);
  for (int k = 1; k <= 300; ++k) {
    ImuSample s;
    s.t = 0.01 * k;
    s.acc = Vec3(0.2 * std::sin(0.05 * k), 0.1, 9.81) + rvec(r, 0.02);
    s.gyro = Vec3(0.0, 0.0, 0.1) + rvec(r, 0.001);
    a.add_imu(s);
    b.add_imu(s);
    if (k % 10 == 5) {
      for (int i = 0; i < 4; ++i) {
        const double d = (anchors[i] - p0).norm() + 0.05 * r.normal();
        const UpdateResult ua = a.update_range(anchors[i], d, 0.03);
        const UpdateResult ub = b.update_range(anchors[i], -1, d, 0.03);
        CHECK(ua.accepted == ub.accepted);
        // Relative to rounding of the innovation (~1e-16 m on ~1 m ranges), not of the NIS itself,
        // which is tiny when the range agrees with the state: the 16-state gain sums in another order.
        CHECK(ua.nis == Approx(ub.nis).epsilon(1e-9).margin(1e-12));
      }
      a.update_height(0.3);
      b.update_height(0.3);
    }
    if (k % 50 == 0) {
      a.update_static(Vec3::Zero(), true, false);
      b.update_static(Vec3::Zero(), true, false);
    }
  }
  CHECK(state_gap(a.state(), b.state()) < 1e-12);
  CHECK(b.anchor_biases().cross.isZero(0.0));
  CHECK(b.anchor_biases().b.isZero(0.0));
  // The bias variances grew by their random walk alone: prior + rw^2 t, over 2.99 s (the
  // filter propagates from the first sample on).
  const double expect = cfg_b.init_sigma_anchor_bias * cfg_b.init_sigma_anchor_bias +
                        cfg_b.anchor_bias_rw * cfg_b.anchor_bias_rw * 2.99;
  CHECK(b.anchor_biases().P(0, 0) == Approx(expect).epsilon(1e-9));
  CHECK(b.anchor_biases().P(4, 4) == 0.0);  // slots beyond n stay empty
}

namespace {

// The paper scenario's drive and IMU with a fourth anchor, and ranges made here with known
// per-anchor biases: d_k = |antenna - a_k| + c + b_k + n, n ~ N(0, 2.5 cm), at the scenario's
// range epochs; the truth is the scenario's (antenna), linearly interpolated.
struct FourAnchorRun {
  std::vector<Vec3> anchors = {{0.0, 0.0, 0.3}, {1.2, 0.0, 0.3}, {0.0, 1.2, 0.3}, {1.2, 1.2, 0.3}};
  // Mean zero, so the split the priors make (the common part to c) leaves each b_k at its truth.
  std::vector<double> bias = {-0.02, 0.08, -0.03, -0.03};  // m
  double c = 0.0;
  testing::PaperRun run;
  AnchorBiasEstimate estimate;
};

FourAnchorRun run_four_anchors(std::uint64_t seed, const TagConfig& ec) {
  FourAnchorRun out;
  sim::PaperScenarioConfig sc;
  sc.seed = seed;
  sim::PaperScenario scenario(sc);
  out.c = scenario.common_range_offset();
  std::vector<sim::SimEvent> events;
  sim::SimEvent ev;
  while (scenario.next(ev)) events.push_back(ev);
  for (const auto& e : events)
    if (e.kind == sim::SimEvent::Kind::Truth) out.run.truth.push_back({e.t, e.truth});
  TagEngine engine(out.anchors, ec);
  sim::Rng noise(100 + seed);
  for (const auto& e : events) {
    FixBatch b;
    if (e.kind == sim::SimEvent::Kind::Imu) b = engine.add_imu(e.imu);
    if (e.kind == sim::SimEvent::Kind::Ranges) {
      const Vec3 p = testing::truth_at(out.run, e.t);
      RangeEpoch re;
      re.t = e.t;
      re.n = 4;
      for (int k = 0; k < 4; ++k)
        re.ranges[k] = {k, (p - out.anchors[k]).norm() + out.c + out.bias[k] + 0.025 * noise.normal()};
      b = engine.add_ranges(re);
    }
    for (int i = 0; i < b.n; ++i) out.run.fixes.push_back(b.fixes[i]);
  }
  out.estimate = engine.anchor_biases();
  out.run.range_offset = engine.range_offset();
  return out;
}

}  // namespace

TEST_CASE("known per-anchor biases on four anchors are found, and the fix is better for it",
          "[ekf][anchor-bias][paper]") {
  const std::uint64_t seed = GENERATE(1, 2);
  TagConfig off;
  TagConfig on = off;
  on.estimate_anchor_biases = true;
  on.ekf.init_sigma_anchor_bias = 0.05;  // m: these anchors are known to be poorly calibrated
  const FourAnchorRun with = run_four_anchors(seed, on);
  const FourAnchorRun without = run_four_anchors(seed, off);
  REQUIRE(with.estimate.n == 4);
  REQUIRE(without.estimate.n == 0);
  const auto e_with = stats::summarize(testing::stop_errors(with.run, FixSource::Fused));
  const auto e_without = stats::summarize(testing::stop_errors(without.run, FixSource::Fused));
  INFO("seed " << seed << ": c true " << with.c << " m, estimated " << with.run.range_offset.c
               << " m; fused over the stops mean/max " << e_with.mean * 100 << " / " << e_with.max * 100
               << " cm with biases, " << e_without.mean * 100 << " / " << e_without.max * 100 << " cm without");
  for (int k = 0; k < 4; ++k) {
    INFO("anchor " << k << ": b true " << with.bias[k] << " m, estimated " << with.estimate.b[k] << " +- "
                   << with.estimate.sigma[k] << " m");
    // What the ranges see, c + b_k, to 1 cm; the split the priors make, b_k itself, to 1.5 cm.
    CHECK(std::abs(with.run.range_offset.c + with.estimate.b[k] - with.c - with.bias[k]) < 0.01);
    CHECK(std::abs(with.estimate.b[k] - with.bias[k]) < 0.015);
    CHECK(with.estimate.sigma[k] < 0.05);  // the data, not only the prior, set it
  }
  CHECK(e_with.n > 1000);
  CHECK(e_with.mean < 0.7 * e_without.mean);
  CHECK(e_with.max < e_without.max);
}

TEST_CASE("paper scenario (three anchors, b_k ~ N(0, 7 mm)): each anchor's total offset c + b_k is "
          "found better than by c alone", "[ekf][anchor-bias][paper]") {
  // With three anchors in 2D only the motion between stops separates the three c + b_k (one
  // redundant range per epoch fixes one combination); the 1 cm prior does the rest.
  const std::uint64_t seed = GENERATE(1, 2, 3);
  sim::PaperScenarioConfig sc;
  sc.seed = seed;
  const sim::PaperScenario scenario(sc);
  const double c = scenario.common_range_offset();
  const std::span<const double> b = scenario.anchor_range_offsets();
  TagConfig off;
  TagConfig on = off;
  on.estimate_anchor_biases = true;
  testing::PaperRun run_off = testing::run_paper(sc, off);
  sim::PaperScenario again(sc);
  TagEngine engine(again.anchors(), on);
  sim::SimEvent ev;
  while (again.next(ev)) {
    if (ev.kind == sim::SimEvent::Kind::Imu) engine.add_imu(ev.imu);
    if (ev.kind == sim::SimEvent::Kind::Ranges) engine.add_ranges(ev.ranges);
  }
  const AnchorBiasEstimate est = engine.anchor_biases();
  REQUIRE(est.n == 3);
  double worst_on = 0.0, worst_off = 0.0;
  for (int k = 0; k < 3; ++k) {
    worst_on = std::max(worst_on, std::abs(engine.range_offset().c + est.b[k] - c - b[k]));
    worst_off = std::max(worst_off, std::abs(run_off.range_offset.c - c - b[k]));
  }
  INFO("seed " << seed << ": worst |c + b_k| error " << worst_on * 1000 << " mm with biases, " << worst_off * 1000
               << " mm with c alone");
  CHECK(worst_on < worst_off);
  CHECK(worst_on < 0.01);
}
