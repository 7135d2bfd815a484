#pragma once
// Rounding of simulated values to what a device reports (1 us stamps, 1 mm ranges, 0.01 dB,
// IMU counts). For a decimal step (1/step a whole number) the rounded count is divided by that
// number, which gives the double nearest the decimal value, so a recording prints "0.019286",
// not "0.019285999999999998".
#include <cmath>

namespace uwbfuse::fusion::sim {

// v rounded to a multiple of step; step <= 0 leaves v as it is.
inline double round_to_step(double v, double step) {
  if (!(step > 0.0)) return v;
  const double inv = std::round(1.0 / step);
  if (inv >= 1.0 && std::abs(inv * step - 1.0) < 1e-12) return std::round(v * inv) / inv;
  return std::round(v / step) * step;
}

}  // namespace uwbfuse::fusion::sim
