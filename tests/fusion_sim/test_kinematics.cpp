// Kinematic consistency of every site scenario: the noise-free IMU, strapdown-integrated from the
// true initial state, reproduces the truth (this checks f_b = R^T (a + g z), the gyro = body rate,
// the mounting and the lever arm together); the truth velocity is the derivative of the truth
// position; a level unit at rest reads +g on z.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "sim_test_util.h"

using namespace uwbfuse::fusion;
using namespace uwbfuse::fusion::sim;
using namespace uwbfuse::fusion::sim::testing;

namespace {

struct Misfit {
  double pos = 0.0, vel = 0.0, att = 0.0;  // worst antenna (m), IMU velocity (m/s), attitude (rad)
  int compared = 0;
  double seconds = 0.0;
};

// Integrates the scenario's noise-free IMU at `rate_factor` times its rate (drops and time offset
// kept) and compares with the truth events at the IMU sample times they share.
Misfit strapdown_misfit(SiteKind kind, double rate_factor) {
  SiteScenarioConfig c = default_site_config(kind);
  make_ideal(c.imu);
  c.imu.rate_hz *= rate_factor;
  c.anchor_ranges.enabled = false;
  const Run r = run(kind, c);
  SiteScenario sc(kind, c);
  REQUIRE(r.imu.size() > 1000);

  std::vector<ImuPoint> s;
  double stamp_err = 0.0;
  for (const auto& e : r.imu) {
    // The stamp is the true time plus the configured offset.
    const double t = e.t - c.imu.time_offset_s;
    stamp_err = std::max(stamp_err, std::abs(t - e.imu_true_t));
    s.push_back({t, e.imu.acc, e.imu.gyro});
  }
  CHECK(stamp_err < 1e-9);

  const TruthState x0 = sc.truth_at(s.front().t);
  NavState x;
  x.q = Eigen::Quaterniond(x0.R);
  x.v = x0.imu_v;
  x.p = x0.imu_p;
  Misfit m;
  m.seconds = s.back().t - s.front().t;
  std::size_t ti = 0;
  for (std::size_t i = 0; i + 1 < s.size(); ++i) {
    x = strapdown_step(x, s, i, c.gravity);
    const double t = s[i + 1].t;
    while (ti < r.truth.size() && r.truth[ti].t < t - 1e-9) ++ti;
    if (ti == r.truth.size() || std::abs(r.truth[ti].t - t) > 1e-9) continue;
    const TruthState& tr = r.truth[ti].truth;
    const Mat3 R = x.q.toRotationMatrix();
    m.pos = std::max(m.pos, (x.p + R * c.lever_arm - tr.p).norm());  // antenna = p + R l
    m.vel = std::max(m.vel, (x.v - tr.imu_v).norm());
    m.att = std::max(m.att, Eigen::AngleAxisd(R.transpose() * tr.R).angle());
    ++m.compared;
  }
  return m;
}

}  // namespace

TEST_CASE("the noise-free IMU integrates to the truth trajectory of every scenario", "[sim][kinematics]") {
  // What is left is the integrator's own truncation error (RK4 on interpolated samples): it falls
  // by 16 per doubling of the rate on the smooth handheld, less where the spline's third
  // derivative steps at its knots. A model error (a wrong sign, a missing term) would not fall.
  for (const SiteKind kind : kAllKinds) {
    const Misfit base = strapdown_misfit(kind, 1.0);
    const Misfit fine = strapdown_misfit(kind, 4.0);
    std::printf("%-13s %.0f s: antenna %.2e / %.2e m, velocity %.2e / %.2e m/s, attitude %.2e / %.2e rad "
                "(IMU at 1x / 4x its rate)\n",
                std::string(to_string(kind)).c_str(), base.seconds, base.pos, fine.pos, base.vel, fine.vel, base.att,
                fine.att);
    INFO(to_string(kind));
    CHECK(base.compared > 1000);
    CHECK(base.pos < 0.03);  // m over the whole run (80-180 s) at the scenario's own rate
    CHECK(fine.pos < 2e-4);  // m
    CHECK(fine.vel < 2e-5);  // m/s
    CHECK(fine.att < 2e-6);  // rad
    CHECK(fine.pos < std::max(base.pos / 8.0, 1e-6));  // converges: integration error, not the model
  }
}

TEST_CASE("a wrong model would not pass: gravity of the wrong sign or a lever arm left out", "[sim][kinematics]") {
  // The same integrator on the cart with the lever arm ignored, and with gravity flipped, misses
  // the truth by far more than the tolerance above: the check has teeth.
  SiteScenarioConfig c = default_site_config(SiteKind::CeilingCart);
  make_ideal(c.imu);
  c.duration_s = 30.0;
  const Run r = run(SiteKind::CeilingCart, c);
  SiteScenario sc(SiteKind::CeilingCart, c);
  std::vector<ImuPoint> s;
  for (const auto& e : r.imu) s.push_back({e.t, e.imu.acc, e.imu.gyro});
  auto worst = [&](double g, bool use_lever) {
    const TruthState x0 = sc.truth_at(s.front().t);
    NavState x;
    x.q = Eigen::Quaterniond(x0.R);
    x.v = x0.imu_v;
    x.p = x0.imu_p;
    double m = 0.0;
    std::size_t ti = 0;
    for (std::size_t i = 0; i + 1 < s.size(); ++i) {
      x = strapdown_step(x, s, i, g);
      while (ti < r.truth.size() && r.truth[ti].t < s[i + 1].t - 1e-9) ++ti;
      if (ti == r.truth.size() || std::abs(r.truth[ti].t - s[i + 1].t) > 1e-9) continue;
      const Vec3 antenna = x.p + (use_lever ? Vec3(x.q.toRotationMatrix() * c.lever_arm) : Vec3::Zero());
      m = std::max(m, (antenna - r.truth[ti].truth.p).norm());
    }
    return m;
  };
  CHECK(worst(c.gravity, true) < 1e-3);
  CHECK(worst(c.gravity, false) > 0.1);  // the lever arm is 0.22 m
  CHECK(worst(-c.gravity, true) > 100.0);
}

TEST_CASE("the truth velocity is the derivative of the truth position", "[sim][kinematics]") {
  for (const SiteKind kind : kAllKinds) {
    SiteScenarioConfig c = default_site_config(kind);
    c.imu_enabled = false;
    const Run r = run(kind, c);
    const double h = 1.0 / c.truth_rate_hz;
    double worst = 0.0, scale = 0.0;
    for (std::size_t i = 2; i + 2 < r.truth.size(); ++i) {
      // Fourth-order central difference of the 50 Hz truth positions.
      const Vec3 fd = (-r.truth[i + 2].truth.p + 8.0 * r.truth[i + 1].truth.p - 8.0 * r.truth[i - 1].truth.p +
                       r.truth[i - 2].truth.p) /
                      (12.0 * h);
      worst = std::max(worst, (fd - r.truth[i].truth.v).norm());
      scale = std::max(scale, r.truth[i].truth.v.norm());
    }
    std::printf("%-13s truth velocity vs finite difference: %.2e m/s (peak speed %.2f m/s)\n",
                std::string(to_string(kind)).c_str(), worst, scale);
    INFO(to_string(kind));
    CHECK(scale > 0.5);
    CHECK(worst < 1e-3);
  }
}

TEST_CASE("at rest and level the ideal IMU reads (0, 0, +g) and no rate", "[sim][kinematics]") {
  // The cart stands still at the start (first_stop_s); without the mounting rotation the IMU is
  // level there.
  SiteScenarioConfig c = default_site_config(SiteKind::CeilingCart);
  make_ideal(c.imu);
  c.mount_rpy_deg.setZero();
  c.duration_s = 2.0;
  const Run r = run(SiteKind::CeilingCart, c);
  REQUIRE(!r.imu.empty());
  for (const auto& e : r.imu) {
    CHECK(e.imu.acc.x() == Approx(0.0).margin(1e-12));
    CHECK(e.imu.acc.y() == Approx(0.0).margin(1e-12));
    CHECK(e.imu.acc.z() == Approx(c.gravity).epsilon(1e-12));
    CHECK(e.imu.gyro.norm() < 1e-12);
  }
}
