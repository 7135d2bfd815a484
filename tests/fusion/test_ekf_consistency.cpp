// Statistical consistency of the 16-state ESKF (Monte Carlo NEES and NIS against their chi-square
// bounds), convergence from a wrong start, and recovery after an outlier burst. The truth is
// simulated here with exactly the filter's models (white IMU noise of the filter's densities,
// ranges |p - a| + c + white noise), so a consistent filter must land inside the bounds.
#include <catch2/catch.hpp>
#include <array>
#include <cmath>
#include <vector>

#include "fusion/ekf/imu_ekf.h"
#include "fusion/ekf/propagator.h"
#include "fusion/engine/tag_engine.h"
#include "fusion/sim/random.h"

using namespace uwbfuse::fusion;
using namespace uwbfuse::fusion::ekf;

namespace {

const std::vector<Vec3> kAnchors = {{0.0, 0.0, 0.3}, {1.2, 0.0, 0.3}, {0.0, 1.2, 0.3}};
constexpr double kG = 9.80665;
constexpr double kImuDt = 0.01;  // s, 100 Hz

// Chi-square quantile by Wilson-Hilferty (relative error < 1e-3 for k >= 50, the sizes used here).
double chi2_quantile(double k, double z) {
  const double a = 2.0 / (9.0 * k);
  const double c = 1.0 - a + z * std::sqrt(a);
  return k * c * c * c;
}
constexpr double kZ975 = 1.959964;  // standard normal 97.5 % quantile: two-sided 95 % bounds

Vec3 normal3(sim::Rng& r) { return Vec3(r.normal(), r.normal(), r.normal()); }

// A still tag at `p`, level with heading `yaw`, its IMU with constant biases and white noise of the
// filter's own densities; ranges with the common offset c and white noise sigma_r.
struct StaticTruth {
  Vec3 p;  // the IMU's
  Vec3 lever = Vec3::Zero();  // the UWB antenna in the IMU's body frame
  Quat q;
  Vec3 ba, bg;
  double c = 0.0;
  ImuNoiseDensities noise;
  double sigma_r = 0.03;

  ImuSample imu(double t, sim::Rng& r) const {
    ImuSample s;
    s.t = t;
    const double k = 1.0 / std::sqrt(kImuDt);  // density -> per-sample sigma
    s.acc = q.conjugate() * Vec3(0.0, 0.0, kG) + ba + noise.accel_white.cwiseProduct(normal3(r)) * k;
    s.gyro = bg + noise.gyro_white.cwiseProduct(normal3(r)) * k;
    return s;
  }
  Vec3 antenna() const { return p + q * lever; }
  double range(int anchor, sim::Rng& r) const {
    return (antenna() - kAnchors[anchor]).norm() + c + sigma_r * r.normal();
  }
};

ImuEkfConfig consistency_config() {
  ImuEkfConfig cfg;
  cfg.noise_inflation = 1.0;    // the truth's noise is exactly the model's
  cfg.range_gate = 0.0;         // no gate: a gate truncates the NIS distribution (biases it low)
  cfg.position_gate = 0.0;
  cfg.init_sigma_yaw = 5.0 * kDeg;  // heading is unobservable while still: keep it linear
  return cfg;
}

// A still tag somewhere in [0.2, 0.2 + side]^2 m at the anchors' height, any heading, its IMU
// biases and range offset drawn from the filter's priors (with the filter's noise and lever arm).
StaticTruth draw_truth(sim::Rng& r, const ImuEkfConfig& cfg, double side) {
  StaticTruth tr;
  tr.p = Vec3(0.2 + side * r.uniform(), 0.2 + side * r.uniform(), 0.3);
  tr.q = Quat(Eigen::AngleAxisd(2.0 * std::numbers::pi * r.uniform(), Vec3::UnitZ()));
  tr.ba = cfg.init_sigma_accel_bias * normal3(r);
  tr.bg = cfg.init_sigma_gyro_bias * normal3(r);
  tr.c = cfg.init_sigma_range_offset * r.normal();
  tr.noise = cfg.noise;
  tr.sigma_r = cfg.range_sigma;
  tr.lever = cfg.lever_arm;
  return tr;
}

// The filter starts from the truth less an error drawn from its own prior (nominal biases and
// offset 0, so their errors are the truth's values, drawn from the same prior by draw_truth), and
// has taken the first IMU sample.
ImuEkf start_from_prior(const StaticTruth& tr, const ImuEkfConfig& cfg, sim::Rng& r) {
  const double sp = 0.05;  // m, initial position sigma
  const Vec3 p0 = tr.antenna() + sp * normal3(r);
  const Vec3 dth(cfg.init_sigma_tilt * r.normal(), cfg.init_sigma_tilt * r.normal(),
                 cfg.init_sigma_yaw * r.normal());
  const Quat q0 = (tr.q * quat_exp(-dth)).normalized();  // q_true = q0 (x) Exp(dth)
  ImuEkf f;
  f.initialise(0.0, p0, Mat3::Identity() * sp * sp, q0, Vec3::Zero(), cfg);
  f.mutable_state().x.v = cfg.init_sigma_velocity * normal3(r);  // truth v = 0
  f.add_imu(tr.imu(0.0, r));
  return f;
}

// Runs `f` on the still truth for `seconds`: the 100 Hz IMU, and at 10 Hz (5 ms off the IMU grid)
// `update_range(a)` for anchors 0 .. n_anchors-1, each of which must pass, then a height fix.
// Adds every range's NIS to nis_sum, nis_n.
template <class RangeUpdate>
void run_still(ImuEkf& f, const StaticTruth& tr, const ImuEkfConfig& cfg, sim::Rng& r, double seconds,
               int n_anchors, double& nis_sum, long& nis_n, RangeUpdate update_range) {
  for (int k = 1; k <= static_cast<int>(seconds / kImuDt); ++k) {
    const double t = k * kImuDt;
    if (k % 10 == 5) {
      f.propagate_to(t - 0.005);
      for (int a = 0; a < n_anchors; ++a) {
        const UpdateResult u = update_range(a);
        REQUIRE(u.accepted);
        nis_sum += u.nis;
        ++nis_n;
      }
      f.update_height(tr.antenna().z() + cfg.height_sigma * r.normal());
    }
    f.add_imu(tr.imu(t, r));
  }
}

}  // namespace

TEST_CASE("Monte Carlo NEES of position and NIS of ranges are inside their 95 % bounds",
          "[ekf][consistency]") {
  constexpr int kRuns = 50;
  constexpr double kSeconds = 10.0;
  // Without and with a lever arm: with one, the ranges see the attitude too (lever_arm.h), and
  // the filter starts from a fix of the antenna, not of the IMU.
  const Vec3 lever = GENERATE(Vec3(0.0, 0.0, 0.0), Vec3(0.15, 0.05, 0.02));
  ImuEkfConfig cfg = consistency_config();
  cfg.lever_arm = lever;
  double nees_p_sum = 0.0, nees_c_sum = 0.0, nis_sum = 0.0;
  long nis_n = 0;
  for (int run = 0; run < kRuns; ++run) {
    sim::Rng r(1000 + run);
    const StaticTruth tr = draw_truth(r, cfg, 0.6);
    ImuEkf f = start_from_prior(tr, cfg, r);
    run_still(f, tr, cfg, r, kSeconds, 3, nis_sum, nis_n,
              [&](int a) { return f.update_range(kAnchors[a], tr.range(a, r), cfg.range_sigma); });
    const State& s = f.state();
    const Vec3 ep = tr.p - s.x.p;
    nees_p_sum += ep.dot(s.P.block<3, 3>(kP, kP).ldlt().solve(ep));
    const double ec = tr.c - s.x.c;
    nees_c_sum += ec * ec / s.P(kC, kC);
  }
  const double nees_p = nees_p_sum / kRuns, nees_c = nees_c_sum / kRuns, nis = nis_sum / nis_n;
  // Average of kRuns chi-square(3) (position) or chi-square(1) values: chi2(kRuns dof) / kRuns.
  const double p_lo = chi2_quantile(3 * kRuns, -kZ975) / kRuns, p_hi = chi2_quantile(3 * kRuns, kZ975) / kRuns;
  const double c_lo = chi2_quantile(kRuns, -kZ975) / kRuns, c_hi = chi2_quantile(kRuns, kZ975) / kRuns;
  const double n_lo = chi2_quantile(static_cast<double>(nis_n), -kZ975) / nis_n;
  const double n_hi = chi2_quantile(static_cast<double>(nis_n), kZ975) / nis_n;
  INFO("lever arm " << lever.transpose() << " m: position NEES " << nees_p << " in [" << p_lo << ", " << p_hi << "]; offset NEES " << nees_c
                        << " in [" << c_lo << ", " << c_hi << "]; range NIS " << nis << " over "
                        << nis_n << " updates in [" << n_lo << ", " << n_hi << "]");
  CHECK(nees_p > p_lo);
  CHECK(nees_p < p_hi);
  CHECK(nees_c > c_lo);
  CHECK(nees_c < c_hi);
  CHECK(nis > n_lo);
  CHECK(nis < n_hi);
}

TEST_CASE("with per-anchor bias states: Monte Carlo NEES of [p c b_k] and NIS of ranges inside their 95 % bounds",
          "[ekf][consistency][anchor-bias]") {
  // Four anchors, each range |antenna - a_k| + c + b_k + noise with c and the b_k drawn from the
  // filter's priors: the augmented covariance [P cross; cross^T Pb] must describe the joint error
  // of position, common offset and every b_k (8 dimensions), not only the 16-state part.
  const std::vector<Vec3> anchors = {{0.0, 0.0, 0.3}, {1.2, 0.0, 0.3}, {0.0, 1.2, 0.3}, {1.2, 1.2, 0.3}};
  constexpr int kRuns = 250, kN = 4, kDim = 3 + 1 + kN;  // 250 runs: bounds of +-6 % on the mean NEES
  constexpr double kSeconds = 10.0;
  ImuEkfConfig cfg = consistency_config();
  cfg.anchor_biases = kN;
  cfg.init_sigma_anchor_bias = 0.02;  // m: large enough that the ranges, not only the prior, move them
  double nees_sum = 0.0, nis_sum = 0.0;
  long nis_n = 0;
  for (int run = 0; run < kRuns; ++run) {
    sim::Rng r(3000 + run);
    const StaticTruth tr = draw_truth(r, cfg, 0.8);
    ImuEkf f = start_from_prior(tr, cfg, r);
    REQUIRE(f.anchor_biases().n == kN);
    std::array<double, kN> b{};
    for (double& bk : b) bk = cfg.init_sigma_anchor_bias * r.normal();  // nominal 0: error = truth
    run_still(f, tr, cfg, r, kSeconds, kN, nis_sum, nis_n, [&](int a) {
      const double d = (tr.antenna() - anchors[a]).norm() + tr.c + b[a] + cfg.range_sigma * r.normal();
      return f.update_range(anchors[a], a, d, cfg.range_sigma);
    });
    const State& s = f.state();
    // The joint error [dp dc db] and its covariance, gathered from the three blocks.
    Eigen::Matrix<double, kDim, 1> e;
    Eigen::Matrix<double, kDim, kDim> P;
    const std::array<int, 4> idx16 = {kP, kP + 1, kP + 2, kC};
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) P(i, j) = s.P(idx16[i], idx16[j]);
      for (int j = 0; j < kN; ++j) P(i, 4 + j) = P(4 + j, i) = s.bias.cross(idx16[i], j);
    }
    P.bottomRightCorner<kN, kN>() = s.bias.P.topLeftCorner<kN, kN>();
    e.head<3>() = tr.p - s.x.p;
    e(3) = tr.c - s.x.c;
    for (int j = 0; j < kN; ++j) e(4 + j) = b[j] - s.bias.b(j);
    nees_sum += e.dot(P.ldlt().solve(e));
  }
  const double nees = nees_sum / kRuns, nis = nis_sum / nis_n;
  const double lo = chi2_quantile(kDim * kRuns, -kZ975) / kRuns, hi = chi2_quantile(kDim * kRuns, kZ975) / kRuns;
  const double n_lo = chi2_quantile(static_cast<double>(nis_n), -kZ975) / nis_n;
  const double n_hi = chi2_quantile(static_cast<double>(nis_n), kZ975) / nis_n;
  INFO("NEES of [p c b_0..b_3] " << nees << " in [" << lo << ", " << hi << "]; range NIS " << nis << " over " << nis_n
                                 << " updates in [" << n_lo << ", " << n_hi << "]");
  CHECK(nees > lo);
  CHECK(nees < hi);
  CHECK(nis > n_lo);
  CHECK(nis < n_hi);
}

TEST_CASE("convergence from a start 1 m off, with an honest prior", "[ekf][consistency]") {
  ImuEkfConfig cfg;
  StaticTruth tr;
  tr.p = Vec3(0.6, 0.3, 0.3);
  tr.q = Quat(Eigen::AngleAxisd(0.7, Vec3::UnitZ()));
  tr.ba = Vec3(0.02, -0.01, 0.03);
  tr.bg = Vec3(0.002, -0.001, 0.003);
  tr.c = 0.12;  // the paper scenario's antenna-delay offset
  tr.noise = paper_imu_noise();
  sim::Rng r(7);
  ImuEkf f;
  const Vec3 p0 = tr.p + Vec3(0.8, 0.6, 0.0);  // 1 m off
  f.initialise(0.0, p0, Mat3::Identity(), tr.q, Vec3::Zero(), cfg);
  f.add_imu(tr.imu(0.0, r));
  double last_bad = 0.0;  // s, the last epoch with a position error of 10 cm or more
  double worst_late = 0.0;
  for (int k = 1; k <= 1000; ++k) {  // 10 s
    const double t = k * kImuDt;
    if (k % 10 == 5) {
      f.propagate_to(t);
      for (int a = 0; a < 3; ++a) f.update_range(kAnchors[a], tr.range(a, r), cfg.range_sigma);
      f.update_height(tr.p.z());
      const double e = (f.state().x.p - tr.p).head<2>().norm();
      if (e >= 0.10) last_bad = t;
      if (t > 5.0) worst_late = std::max(worst_late, e);
    }
    f.add_imu(tr.imu(t, r));
  }
  INFO("error >= 10 cm until t = " << last_bad << " s; worst after 5 s " << worst_late << " m; c "
                                   << f.state().x.c << " m");
  CHECK(last_bad < 1.0);
  CHECK(worst_late < 0.03);
  CHECK(std::abs(f.state().x.c - tr.c) < 0.01);
}

TEST_CASE("an outlier burst on one anchor is gated out: no jump, no reset, bounded covariance",
          "[engine][consistency]") {
  // The default engine (tight, offset estimated) on a still tag with the paper's IMU noise and a
  // 12 cm common range offset; from 10 s to 12 s every range to A1 reads 1 m long (NLOS).
  TagEngine engine(kAnchors, TagConfig{});
  StaticTruth tr;
  tr.p = Vec3(0.5, 0.4, 0.3);
  tr.q = Quat(Eigen::AngleAxisd(0.3, Vec3::UnitZ()));
  tr.ba = Vec3(0.02, -0.01, 0.03);
  tr.bg = Vec3(0.002, -0.001, 0.003);
  tr.c = 0.12;
  tr.noise = paper_imu_noise();
  sim::Rng r(11);
  double trace_before = 0.0, trace_max_burst = 0.0, err_max_burst = 0.0, err_before = 0.0;
  long gated_before = 0;
  for (int k = 0; k < 2000; ++k) {  // 20 s
    const double t = k * kImuDt;
    engine.add_imu(tr.imu(t, r));
    if (k % 10 != 5) continue;
    RangeEpoch e;
    e.t = t;
    const bool burst = t >= 10.0 && t < 12.0;
    for (int a = 0; a < 3; ++a) e.ranges[e.n++] = Range{a, tr.range(a, r) + (burst && a == 1 ? 1.0 : 0.0)};
    const FixBatch b = engine.add_ranges(e);
    for (int i = 0; i < b.n; ++i) {
      const Fix& f = b.fixes[i];
      if (f.source != FixSource::Fused) continue;
      const double err = (f.p - tr.p).head<2>().norm();
      if (t > 8.0 && t < 10.0) {
        trace_before = std::max(trace_before, f.cov.trace());
        err_before = std::max(err_before, err);
        gated_before = engine.counters().ranges_gated;
      }
      if (t >= 10.0 && t < 14.0) {
        trace_max_burst = std::max(trace_max_burst, f.cov.trace());
        err_max_burst = std::max(err_max_burst, err);
      }
    }
  }
  const EngineCounters& n = engine.counters();
  INFO("before the burst: error <= " << err_before << " m, trace <= " << trace_before
                                     << " m^2; burst and 2 s after: error <= " << err_max_burst
                                     << " m, trace <= " << trace_max_burst << " m^2; gated "
                                     << n.ranges_gated - gated_before << ", resets " << n.ekf_resets);
  REQUIRE(trace_before > 0.0);
  CHECK(n.ranges_gated - gated_before >= 19);  // of the 20 bad ranges
  CHECK(n.ranges_gated - gated_before <= 25);  // and hardly a good one
  CHECK(n.ekf_resets == 0);
  CHECK(err_max_burst < 0.03);
  CHECK(trace_max_burst < 4.0 * trace_before);
  CHECK(engine.range_offset().estimated);
  CHECK(std::abs(engine.range_offset().c - tr.c) < 0.01);
}
