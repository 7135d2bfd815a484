#pragma once
// IMU mechanisation (strapdown, anchors' frame z up) and the error-state transition.
//   a_w = R(q) (f_b - ba) - (0, 0, g)      f_b: specific force (level and still: (0, 0, +g))
//   p' = p + v dt + a_w dt^2 / 2,  v' = v + a_w dt,  q' = q (x) Exp((w_b - bg) dt)
//   c' = c (the range offset is a random constant with a tiny random walk)
// R is held at its value at the start of the step (zero-order hold of the sample over dt), and
// F below is the exact first-order Jacobian of exactly this discrete map.
#include "fusion/ekf/imu_noise.h"
#include "fusion/ekf/state.h"

namespace uwbfuse::fusion::ekf {

void propagate_nominal(Nominal& x, const Vec3& acc, const Vec3& gyro, double dt, double gravity);

// d(dx_{k+1}) / d(dx_k) for the map above.
ErrMat transition_matrix(const Nominal& x, const Vec3& acc, const Vec3& gyro, double dt);

// Discrete process noise: continuous spectral densities integrated over dt (white accel noise
// enters v with variance s^2 dt and p with s^2 dt^3 / 3, and so on). range_offset_rw: random
// walk of the range offset c, m/sqrt(s) (0: c is a pure constant, or not estimated at all).
ErrMat process_noise(const Nominal& x, double dt, const ImuNoiseDensities& n,
                     double range_offset_rw = 0.0);

// Nominal and covariance together: P' = F P F^T + Q.
void propagate(State& s, const Vec3& acc, const Vec3& gyro, double dt, double gravity,
               const ImuNoiseDensities& n, double range_offset_rw = 0.0);

// The per-anchor range biases' share of the same step (no-op when s.bias.n == 0): call it with
// the nominal state *before* propagate() moves it. cross' = F cross, Pb' = Pb + q_b dt with
// anchor_bias_rw in m/sqrt(s). Separate from propagate() so the 16-state step stays as it is.
void propagate_anchor_biases(AnchorBiases& ab, const Nominal& x, const Vec3& acc, const Vec3& gyro, double dt,
                             double anchor_bias_rw);

}  // namespace uwbfuse::fusion::ekf
