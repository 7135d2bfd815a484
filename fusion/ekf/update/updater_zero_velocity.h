#pragma once
// Zero-velocity update (ZUPT) and zero-angular-rate update while the IMU says the target is
// static: v = 0 (sigma_v, m/s) makes velocity, tilt and accel bias observable; the mean gyro
// reading then measures the gyro bias directly (the true rate is zero), which stops heading
// drift during the 15 s stands.
#include "fusion/ekf/update/kalman_update.h"

namespace uwbfuse::fusion::ekf {

// gate > 0: skip the update unless v = 0 is statistically consistent with the filter (NIS test),
// which tells a real stop from a constant-velocity cruise that only looks quiet to the IMU.
inline UpdateResult update_zero_velocity(State& s, double sigma_v, double gate = 0.0) {
  const Mat3 R = Mat3::Identity() * sigma_v * sigma_v;
  return kalman_update_states<3>(s, Vec3(-s.x.v), kV, R, gate);
}

// mean_gyro: average raw gyro reading over the static window (rad/s); sigma in rad/s.
inline UpdateResult update_zero_rate(State& s, const Vec3& mean_gyro, double sigma) {
  const Mat3 R = Mat3::Identity() * sigma * sigma;
  return kalman_update_states<3>(s, Vec3(mean_gyro - s.x.bg), kBg, R, 0.0);
}

}  // namespace uwbfuse::fusion::ekf
