#pragma once
// The zero-velocity decision and update, in one object (like OpenVINS's UpdaterZeroVelocity).
// A still IMU (StaticDetector: quiet specific force and rate over its window) is necessary but
// not sufficient: a steady drive is quiet to an IMU too. So v = 0 is applied only when the
// filter's own world acceleration is near zero and either its speed is small or v = 0 passes a
// chi-square test; the mean rate then measures the gyro bias (the true rate is zero), which stops
// heading drift during stops. "Near zero" is a chi-square test of a = R (f - ba) - g against
// its covariance from the filter's tilt and bias (J P J^T, J = [-R [f]x, -R]) plus (max_accel/3)^2
// per axis: a filter that has just started knows neither and needs the stops to learn them,
// while at a settled stop the tilt and bias errors cancel in a (their combination is what a still
// IMU measures), so the test is then about as tight as |a| < max_accel.
#include "fusion/state/state_helper.h"
#include "fusion/update/static_detector.h"

namespace uwbfuse::fusion::update {

struct ZeroVelocityConfig {
  bool enabled = true;
  double max_speed = 0.03;   // m/s: below it v = 0 is applied without the chi-square test
  double max_accel = 0.05;   // m/s^2: the filter's world acceleration must be below this
  int every = 10;            // samples between static updates (a 0.5 s window need not be re-told at 100 Hz)
  double sigma_v = 0.005;    // m/s
  double sigma_rate = 1e-3;  // rad/s
};

class ZeroVelocityPolicy {
 public:
  explicit ZeroVelocityPolicy(const ZeroVelocityConfig& c = {}) : cfg_(c) {}

  // Whether this sample may carry a static update at all (the IMU's side of the decision).
  bool due(long samples, const StaticDetector& d) const {
    return cfg_.enabled && (cfg_.every <= 1 || samples % cfg_.every == 0) && d.accel_quiet();
  }

  // The filter's side, then the update. True: v = 0 was applied.
  bool apply(state::ImuState& s, const StaticDetector& d, double gravity) const {
    using namespace state;
    const Mat3 R = s.x.q.toRotationMatrix();
    const Vec3 f = d.mean_acc() - s.x.ba;
    const Vec3 a_world = R * f - Vec3(0.0, 0.0, gravity);
    Eigen::Matrix<double, 3, 6> J;
    J.leftCols<3>() = -R * skew(f);
    J.rightCols<3>() = -R;
    Eigen::Matrix<double, 6, 6> Pq;
    Pq << s.P.block<3, 3>(kTh, kTh), s.P.block<3, 3>(kTh, kBa), s.P.block<3, 3>(kBa, kTh), s.P.block<3, 3>(kBa, kBa);
    const double floor = cfg_.max_accel / 3.0;
    const Mat3 Sa = J * Pq * J.transpose() + Mat3::Identity() * (floor * floor);
    if (a_world.dot(Sa.ldlt().solve(a_world)) > core::kChi2_999[3]) return false;
    const double gate = s.x.v.norm() >= cfg_.max_speed ? core::kChi2_999[3] : 0.0;
    const Mat3 Rv = Mat3::Identity() * (cfg_.sigma_v * cfg_.sigma_v);
    if (!StateHelper::update_states<3>(s, Vec3(-s.x.v), kV, Rv, gate).accepted) return false;
    if (d.is_static()) {
      const Mat3 Rw = Mat3::Identity() * (cfg_.sigma_rate * cfg_.sigma_rate);
      StateHelper::update_states<3>(s, Vec3(d.mean_gyro() - s.x.bg), kBg, Rw, 0.0);
    }
    return true;
  }

  const ZeroVelocityConfig& config() const { return cfg_; }

 private:
  ZeroVelocityConfig cfg_;
};

}  // namespace uwbfuse::fusion::update
