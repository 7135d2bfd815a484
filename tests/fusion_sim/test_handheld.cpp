// The handheld rig: the IMU's stamps are offset from the motion by the configured time (found
// back by cross-correlating the gyro magnitude with the truth's angular rate), samples dropped so
// the interval is 5 or 10 ms and the rate swings between 100 and 200 Hz, never still, a lever arm
// of 10-20 cm.
#include <catch2/catch.hpp>
#include <cmath>

#include "sim_test_util.h"

using namespace uwbfuse::fusion;
using namespace uwbfuse::fusion::sim;
using namespace uwbfuse::fusion::sim::testing;

namespace {

// Linear interpolation of (t, v) samples (t increasing) at time t.
double interp(const std::vector<double>& ts, const std::vector<double>& vs, double t) {
  auto it = std::upper_bound(ts.begin(), ts.end(), t);
  if (it == ts.begin()) return vs.front();
  if (it == ts.end()) return vs.back();
  const std::size_t i = static_cast<std::size_t>(it - ts.begin());
  const double w = (t - ts[i - 1]) / (ts[i] - ts[i - 1]);
  return vs[i - 1] + w * (vs[i] - vs[i - 1]);
}

// The lag (s) by which the IMU's |gyro| (on its stamps) trails the truth's |omega| (on the truth
// clock): the maximum of their cross-correlation over +-200 ms in 1 ms steps.
double gyro_lag(const Run& r) {
  std::vector<double> ti, gi, tt, wt;
  for (const auto& e : r.imu) {
    ti.push_back(e.t);
    gi.push_back(e.imu.gyro.norm());
  }
  for (const auto& e : r.truth) {
    tt.push_back(e.t);
    wt.push_back(e.truth.omega_b.norm());
  }
  const double t0 = 1.0, t1 = r.truth.back().t - 1.0, dt = 0.002;
  std::vector<double> w;
  double wmean = 0.0;
  for (double t = t0; t <= t1; t += dt) {
    w.push_back(interp(tt, wt, t));
    wmean += w.back();
  }
  wmean /= w.size();
  double best = -1e300, best_lag = 0.0;
  for (int lag_ms = -200; lag_ms <= 200; ++lag_ms) {
    const double lag = lag_ms * 1e-3;
    std::vector<double> g;
    double gmean = 0.0;
    for (std::size_t i = 0; i < w.size(); ++i) {
      g.push_back(interp(ti, gi, t0 + i * dt + lag));
      gmean += g.back();
    }
    gmean /= g.size();
    double sxy = 0.0, sxx = 0.0, syy = 0.0;
    for (std::size_t i = 0; i < w.size(); ++i) {
      sxy += (w[i] - wmean) * (g[i] - gmean);
      sxx += (w[i] - wmean) * (w[i] - wmean);
      syy += (g[i] - gmean) * (g[i] - gmean);
    }
    const double corr = sxy / std::sqrt(sxx * syy);
    if (corr > best) {
      best = corr;
      best_lag = lag;
    }
  }
  return best_lag;
}

}  // namespace

TEST_CASE("handheld: the IMU time offset is applied (found back by cross-correlation)", "[sim][handheld]") {
  for (const double offset : {0.030, -0.045, 0.0}) {
    INFO("configured offset " << offset << " s");
    SiteScenarioConfig c = default_site_config(SiteKind::Handheld);  // with all the IMU's noise
    c.imu.time_offset_s = offset;
    c.duration_s = 60.0;
    const Run r = run(SiteKind::Handheld, c);
    CHECK(gyro_lag(r) == Approx(offset).margin(0.0025));
  }
  CHECK(default_site_config(SiteKind::Handheld).imu.time_offset_s == 0.030);
}

TEST_CASE("handheld: samples 5 or 10 ms apart, the rate swinging between 100 and 200 Hz", "[sim][handheld]") {
  const SiteScenarioConfig c = default_site_config(SiteKind::Handheld);
  CHECK(c.imu.rate_hz == 200.0);
  const Run r = run(SiteKind::Handheld, c);
  std::size_t n5 = 0, n10 = 0;
  for (std::size_t i = 1; i < r.imu.size(); ++i) {
    const double dt = r.imu[i].t - r.imu[i - 1].t;
    CHECK(dt >= 0.005 - 1e-6);
    CHECK(dt <= 0.010 + 1e-6);
    n5 += std::abs(dt - 0.005) < 1e-6;
    n10 += std::abs(dt - 0.010) < 1e-6;
  }
  CHECK(n5 + n10 == r.imu.size() - 1);
  CHECK(n10 > r.imu.size() / 10);
  // Samples per 1 s window.
  int lo = 1000, hi = 0;
  for (double t = 0.5; t + 1.0 < r.imu.back().t; t += 0.5) {
    int n = 0;
    for (const auto& e : r.imu) n += e.t >= t && e.t < t + 1.0;
    lo = std::min(lo, n);
    hi = std::max(hi, n);
  }
  CHECK(lo >= 100);
  CHECK(lo < 125);
  CHECK(hi > 190);
  CHECK(hi <= 201);
}

TEST_CASE("handheld: never still, turning about all three axes all the time, 10-20 cm lever arm", "[sim][handheld]") {
  const SiteScenarioConfig c = default_site_config(SiteKind::Handheld);
  CHECK(c.lever_arm.norm() >= 0.10);
  CHECK(c.lever_arm.norm() <= 0.20);
  SiteScenario sc(SiteKind::Handheld, c);
  double vmin = 1e9;
  bool every_window_moves = true;
  for (double t0 = 0.0; t0 + 2.0 <= sc.duration(); t0 += 1.0) {
    // In every 2 s window each body rate axis spans more than 0.2 rad/s and the rig moves.
    Vec3 lo = Vec3::Constant(1e9), hi = Vec3::Constant(-1e9);
    for (double t = t0; t < t0 + 2.0; t += 0.01) {
      const Kinematics k = sc.imu_kinematics(t);
      lo = lo.cwiseMin(k.omega_b);
      hi = hi.cwiseMax(k.omega_b);
      vmin = std::min(vmin, k.v.norm());
    }
    every_window_moves = every_window_moves && ((hi - lo).minCoeff() > 0.2);
  }
  CHECK(every_window_moves);
  CHECK(vmin > 0.1);  // m/s: nothing like a stop
}
