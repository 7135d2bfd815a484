#pragma once
// The EKF's IMU process noise from fitted Allan terms.
//
// Continuous model per axis: rate = true rate + bias + w,  d(bias)/dt = w_b, with w white of
// power spectral density sigma_g^2 = N^2 (N the angle random walk) and w_b white of PSD
// sigma_bg^2 = K^2 (K the rate random walk). Discretised over a step dt:
//   a random walk driven by PSD sigma^2 grows by variance sigma^2 dt  (angle from N, bias from K);
//   one rate sample averaged over dt has variance N^2 / dt.
// Bias instability (flicker) and quantization have no exact finite-state form and are not in the
// model; docs/allan.md says how the EKF treats them. Absent terms are NaN.
#include <array>

#include "fusion/allan/noise_terms.h"
#include "fusion/state/imu_noise.h"
#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::allan {

struct ImuNoise {
  Vec3 gyro_white = Vec3::Constant(kNaN);     // rad/s/sqrt(Hz)   = N of each gyro axis
  Vec3 gyro_bias_rw = Vec3::Constant(kNaN);   // rad/s^2/sqrt(Hz) = K of each gyro axis
  Vec3 accel_white = Vec3::Constant(kNaN);    // m/s^2/sqrt(Hz)   = N of each accel axis (VRW)
  Vec3 accel_bias_rw = Vec3::Constant(kNaN);  // m/s^3/sqrt(Hz)   = K of each accel axis
};

using AxisTerms = std::array<AllanTerms, 3>;  // x, y, z in SI; a missing axis is all NaN

inline void set_gyro(ImuNoise& n, const AxisTerms& gyro) {
  for (int i = 0; i < 3; ++i) {
    n.gyro_white[i] = gyro[i].angle_random_walk;
    n.gyro_bias_rw[i] = gyro[i].rate_random_walk;
  }
}

inline void set_accel(ImuNoise& n, const AxisTerms& accel) {
  for (int i = 0; i < 3; ++i) {
    n.accel_white[i] = accel[i].angle_random_walk;
    n.accel_bias_rw[i] = accel[i].rate_random_walk;
  }
}

inline ImuNoise noise_from_gyro_terms(const AxisTerms& gyro) {
  ImuNoise n;
  set_gyro(n, gyro);
  return n;
}

// Continuous PSD of a density (sigma^2 of the brief): e.g. N^2 in rad^2/s.
constexpr double spectral_density(double density) { return density * density; }
// Variance a random walk driven by `density` gains over dt seconds: density^2 dt.
constexpr double random_walk_variance(double density, double dt) { return density * density * dt; }
// Variance of one sample of white noise of `density` averaged over dt seconds: density^2 / dt.
constexpr double white_sample_variance(double density, double dt) { return density * density / dt; }

// The paper's gyro Allan table (Long & Wu; /work/shared/DESIGN.md), x / y / z, converted to SI.
// Rate ramp of y is given as 0.
inline constexpr std::array<PaperAllanTerms, 3> kPaperGyroAllanPaperUnits = {{
    {7.51e-3, 2.21, 55.4, 148.0, 329.0},
    {3.14e-3, 0.908, 6.39, 0.681, 0.0},
    {3.68e-3, 0.989, 1.05, 0.438, 0.122},
}};
inline constexpr AxisTerms kPaperGyroAllan = {
    from_paper_units(kPaperGyroAllanPaperUnits[0]),
    from_paper_units(kPaperGyroAllanPaperUnits[1]),
    from_paper_units(kPaperGyroAllanPaperUnits[2]),
};

// Fill an EKF density set from a fitted noise model: each finite entry of `n` replaces the
// corresponding entry of `base` (so terms a recording could not show keep the base's values).
inline state::ImuNoiseDensities merged_into(const ImuNoise& n, state::ImuNoiseDensities base) {
  auto take = [](const Vec3& from, Vec3& to) {
    for (int i = 0; i < 3; ++i)
      if (std::isfinite(from[i]) && from[i] > 0) to[i] = from[i];
  };
  take(n.gyro_white, base.gyro_white);
  take(n.gyro_bias_rw, base.gyro_bias_rw);
  take(n.accel_white, base.accel_white);
  take(n.accel_bias_rw, base.accel_bias_rw);
  return base;
}

}  // namespace uwbfuse::fusion::allan
