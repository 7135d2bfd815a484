// Stops: the IMU-only static detector (update/static_detector.h) on simulated windows, and the
// zero-velocity update (update/updater_zero_velocity.h): its effect against the closed-form
// Kalman answer, and its refusals (the filter moves; the filter's own acceleration is not zero).
#include <catch2/catch.hpp>

#include <cmath>

#include "fusion/sim/random.h"
#include "fusion/update/updater_zero_velocity.h"

using namespace uwbfuse::fusion;
using namespace uwbfuse::fusion::state;
using update::StaticDetector;
using update::ZeroVelocityConfig;
using update::ZeroVelocityPolicy;

namespace {

constexpr double kG = 9.80665;
constexpr double kDt = 0.01;  // 100 Hz

Vec3 normal3(sim::Rng& r) { return Vec3(r.normal(), r.normal(), r.normal()); }

// A still IMU at attitude q: gravity in the body frame plus biases and white noise of a MEMS part
// (accelerometer 0.01 m/s^2 and gyroscope 0.002 rad/s per sample: well inside the detector's
// defaults of 0.1 m/s^2 and 0.02 rad/s).
void push_still(StaticDetector& d, const Quat& q, const Vec3& ba, const Vec3& bg, int n, sim::Rng& r) {
  for (int k = 0; k < n; ++k) d.push(q.conjugate() * Vec3(0, 0, kG) + ba + 0.01 * normal3(r), bg + 0.002 * normal3(r));
}

// A level ImuState at rest-ish with the given velocity and a diagonal covariance.
ImuState level_state(const Vec3& v, double sigma_v) {
  ImuState s;
  s.x.v = v;
  s.P = ErrMat::Identity() * 1e-4;
  s.P.block<3, 3>(kTh, kTh) = Mat3::Identity() * 1e-6;
  s.P.block<3, 3>(kBa, kBa) = Mat3::Identity() * 1e-4;
  s.P.block<3, 3>(kV, kV) = Mat3::Identity() * sigma_v * sigma_v;
  return s;
}

}  // namespace

TEST_CASE("static detector: a still window is static, moving ones are not", "[zupt][detector]") {
  sim::Rng r(5);
  const Quat tilted = quat_exp(Vec3(0.1, -0.05, 1.2));
  StaticDetector d;
  SECTION("still, tilted, with biases") {
    push_still(d, tilted, Vec3(0.05, -0.03, 0.02), Vec3(0.004, -0.003, 0.002), StaticDetector::kWindow - 1, r);
    CHECK_FALSE(d.is_static());  // the window is not full yet
    push_still(d, tilted, Vec3(0.05, -0.03, 0.02), Vec3(0.004, -0.003, 0.002), 1, r);
    CHECK(d.full());
    CHECK(d.is_static());
    // The window's mean measures gravity in the body frame (plus the bias) and the gyro bias.
    CHECK((d.mean_acc() - (tilted.conjugate() * Vec3(0, 0, kG) + Vec3(0.05, -0.03, 0.02))).norm() < 0.01);
    CHECK((d.mean_gyro() - Vec3(0.004, -0.003, 0.002)).norm() < 0.002);
  }
  SECTION("walking-like motion: 1 m/s^2 at 2 Hz") {
    for (int k = 0; k < 2 * StaticDetector::kWindow; ++k) {
      const double t = k * kDt;
      const Vec3 a(std::sin(2 * M_PI * 2.0 * t), 0.3 * std::cos(2 * M_PI * 2.0 * t), 0.0);
      d.push(Vec3(0, 0, kG) + a + 0.01 * normal3(r), 0.002 * normal3(r));
      if (d.full()) CHECK_FALSE(d.is_static());
    }
  }
  SECTION("turning in place at a steady 0.2 rad/s: quiet but rotating") {
    for (int k = 0; k < StaticDetector::kWindow; ++k) d.push(Vec3(0, 0, kG) + 0.01 * normal3(r), Vec3(0, 0, 0.2) + 0.002 * normal3(r));
    CHECK(d.accel_quiet());  // the specific force alone says still
    CHECK_FALSE(d.is_static());
  }
  SECTION("a smooth start-off: quiet window, but the specific force drifts from where the quiet began") {
    push_still(d, Quat::Identity(), Vec3::Zero(), Vec3::Zero(), StaticDetector::kWindow, r);
    REQUIRE(d.is_static());
    // Jerk-limited acceleration 0.5 m/s^3 for 1 s: always under the spread limit within a
    // 0.5 s window, but the mean leaves the reference by up to 0.5 m/s^2.
    bool ever_static_late = false;
    for (int k = 0; k < 100; ++k) {
      const double a = 0.5 * k * kDt;
      d.push(Vec3(a, 0, kG) + 0.01 * normal3(r), 0.002 * normal3(r));
      if (k > 40 && d.is_static()) ever_static_late = true;
    }
    CHECK_FALSE(ever_static_late);
  }
  SECTION("clear() forgets the window") {
    push_still(d, tilted, Vec3::Zero(), Vec3::Zero(), StaticDetector::kWindow, r);
    REQUIRE(d.is_static());
    d.clear();
    CHECK_FALSE(d.full());
    CHECK_FALSE(d.is_static());
  }
}

TEST_CASE("zero-velocity update drives v to zero by the Kalman gain and shrinks its covariance", "[zupt][update]") {
  sim::Rng r(6);
  StaticDetector d;
  push_still(d, Quat::Identity(), Vec3::Zero(), Vec3(0.004, -0.003, 0.002), StaticDetector::kWindow, r);
  REQUIRE(d.is_static());
  const ZeroVelocityConfig cfg;
  const ZeroVelocityPolicy zv(cfg);
  const double sv = 0.1;
  // A slow drift (below max_speed: no chi-square test needed).
  ImuState s = level_state(Vec3(0.02, -0.01, 0.01), sv);
  const ImuState before = s;
  REQUIRE(zv.apply(s, d, kG));
  // The velocity block is uncorrelated with the rest here, so per axis: v+ = v R / (P + R) and
  // P+ = P R / (P + R), with R = sigma_v^2.
  const double R = cfg.sigma_v * cfg.sigma_v, p = sv * sv;
  for (int i = 0; i < 3; ++i) {
    CHECK(s.x.v(i) == Approx(before.x.v(i) * R / (p + R)).epsilon(1e-9));
    CHECK(s.P(kV + i, kV + i) == Approx(p * R / (p + R)).epsilon(1e-9));
  }
  CHECK(s.x.v.norm() < 0.01 * before.x.v.norm());
  // The window was static, so the mean rate also measured the gyro bias.
  CHECK((s.x.bg - d.mean_gyro()).norm() < 0.2 * d.mean_gyro().norm());
  CHECK(s.P(kBg, kBg) < before.P(kBg, kBg));
}

TEST_CASE("zero-velocity update is refused when the filter clearly moves", "[zupt][gate]") {
  sim::Rng r(7);
  StaticDetector d;
  push_still(d, Quat::Identity(), Vec3::Zero(), Vec3::Zero(), StaticDetector::kWindow, r);
  REQUIRE(d.accel_quiet());
  const ZeroVelocityPolicy zv;
  SECTION("a confident 1 m/s: the chi-square test (NIS ~ 1 / (1e-4 + 2.5e-5) = 8000 >> 16.3) refuses") {
    ImuState s = level_state(Vec3(1.0, 0.0, 0.0), 0.01);
    const ImuState before = s;
    CHECK_FALSE(zv.apply(s, d, kG));
    CHECK(s.x.v == before.x.v);
    CHECK(s.P == before.P);
  }
  SECTION("the same 0.05 m/s with a loose velocity: NIS ~ 0.25, passes") {
    ImuState s = level_state(Vec3(0.05, 0.0, 0.0), 0.1);
    CHECK(zv.apply(s, d, kG));
    CHECK(s.x.v.norm() < 0.001);
  }
  SECTION("a steady drive at 1 m/s the IMU cannot tell from a stop: still refused") {
    ImuState s = level_state(Vec3(0.0, 1.0, 0.0), 0.05);
    CHECK_FALSE(zv.apply(s, d, kG));
  }
  SECTION("the filter's attitude is confidently 10 deg off the still IMU's gravity: refused") {
    // World acceleration g sin(10 deg) = 1.7 m/s^2 against its spread from a 1e-3 rad tilt and a
    // 1e-2 m/s^2 bias sigma: not a stop as far as the filter knows.
    ImuState s = level_state(Vec3(0.001, 0.0, 0.0), 0.1);
    s.x.q = quat_exp(Vec3(10.0 * kDeg, 0.0, 0.0));
    CHECK_FALSE(zv.apply(s, d, kG));
  }
}
