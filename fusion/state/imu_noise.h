#pragma once
// IMU noise as continuous-time spectral densities, and their derivation from the Allan figures
// of the paper (Long & Wu; see /work/shared/DESIGN.md and docs/fusion.md).
#include <cmath>
#include <numbers>

#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::state {

struct ImuNoiseDensities {
  Vec3 gyro_white;      // rad/s/sqrt(Hz)   (angle random walk)
  Vec3 accel_white;     // m/s^2/sqrt(Hz)   (velocity random walk)
  Vec3 gyro_bias_rw;    // rad/s^2/sqrt(Hz) (rate random walk)
  Vec3 accel_bias_rw;   // m/s^3/sqrt(Hz)
};

inline constexpr double kDeg = std::numbers::pi / 180.0;

// ARW N in deg/sqrt(h) -> rad/s/sqrt(Hz): N deg / sqrt(3600 s) = N/60 deg/sqrt(s).
inline constexpr double arw_to_density(double deg_per_sqrt_h) { return deg_per_sqrt_h * kDeg / 60.0; }
// RRW K in deg/h/sqrt(h) -> rad/s^2/sqrt(Hz): K deg / 3600 s / 60 sqrt(s).
inline constexpr double rrw_to_density(double deg_per_h_sqrt_h) {
  return deg_per_h_sqrt_h * kDeg / 3600.0 / 60.0;
}

// Gyro from the paper's Allan table (x/y/z): ARW 2.21/0.908/0.989 deg/sqrt(h), RRW
// 148/0.681/0.438 deg/h/sqrt(h). Bias instability (55.4/6.39/1.05 deg/h) is flicker noise; a
// random walk cannot represent it exactly, so it is folded in as the random walk that reaches the
// instability level after tau = 100 s: sigma_rw = B / sqrt(tau). The paper gives no accelerometer
// Allan figures: 150 ug/sqrt(Hz) white and 1e-4 m/s^3/sqrt(Hz) bias walk are typical of the
// MEMS parts in 6-axis AHRS units of that class.
inline ImuNoiseDensities paper_imu_noise() {
  ImuNoiseDensities n;
  n.gyro_white = Vec3(arw_to_density(2.21), arw_to_density(0.908), arw_to_density(0.989));
  const double tau = 100.0;
  auto bias_walk = [&](double rrw, double bi_deg_h) {
    const double a = rrw_to_density(rrw);
    const double b = bi_deg_h * kDeg / 3600.0 / std::sqrt(tau);
    return std::sqrt(a * a + b * b);
  };
  n.gyro_bias_rw = Vec3(bias_walk(148, 55.4), bias_walk(0.681, 6.39), bias_walk(0.438, 1.05));
  n.accel_white = Vec3::Constant(150e-6 * 9.80665);
  n.accel_bias_rw = Vec3::Constant(1e-4);
  return n;
}

// The default when the unit is unknown: a consumer 6-axis MEMS part on a moving platform. White
// noise at the high end of such parts' data sheets (accelerometer 400 ug/sqrt(Hz), gyroscope
// 0.03 deg/s/sqrt(Hz)) because platform vibration adds to the sensor's own noise; bias walks that
// let an uncalibrated, temperature-drifting bias move by ~0.01 m/s^2 per minute and ~0.05 deg/s
// in five minutes.
inline ImuNoiseDensities generic_mems_imu_noise() {
  ImuNoiseDensities n;
  n.accel_white = Vec3::Constant(400e-6 * 9.80665);
  n.gyro_white = Vec3::Constant(0.03 * kDeg);
  n.accel_bias_rw = Vec3::Constant(1e-3);
  n.gyro_bias_rw = Vec3::Constant(5e-5);
  return n;
}

}  // namespace uwbfuse::fusion::state
