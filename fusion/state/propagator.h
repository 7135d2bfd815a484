#pragma once
// IMU mechanisation (strapdown, anchors' frame z up) and the error-state covariance step.
//   a_w = R(q) (f_b - ba) - (0, 0, g)      f_b: specific force (level and still: (0, 0, +g))
//   p' = p + v dt + a_w dt^2 / 2,  v' = v + a_w dt,  q' = q (x) Exp((w_b - bg) dt)
// td, c and b are constants with small random walks. R is held at its value at the start of the
// step, and F below is the exact first-order Jacobian of exactly this discrete map.
// The nominal state moves with every sample; the covariance may take one step over several
// samples (ImuFilter's covariance interval), with their mean specific force and rate: the error
// dynamics are slow next to the motion, and the step's cost is independent of the sample rate.
#include "fusion/state/imu_noise.h"
#include "fusion/state/imu_state.h"

namespace uwbfuse::fusion::state {

// Random walks of the parameter states (0: a pure constant).
struct ParameterWalks {
  double td = 0.0;  // s/sqrt(s)
  double c = 0.0;   // m/sqrt(s)
  double b = 0.0;   // m/sqrt(s), each active bias slot
};

// The attitude terms of one step, shared by the mechanisation and the covariance step: R(q) at
// the step's start and the step's rotation Exp((w - bg) dt).
struct StepAttitude {
  Mat3 R;
  Vec3 wdt;
  Quat dq;
};
StepAttitude step_attitude(const Nominal& x, const Vec3& gyro, double dt);

void propagate_nominal(Nominal& x, const Vec3& acc, const Vec3& gyro, double dt, double gravity);
// The same with the step's attitude terms already formed (step_attitude(x, gyro, dt)).
void propagate_nominal(Nominal& x, const StepAttitude& att, const Vec3& acc, double dt, double gravity);

// d(dx_{k+1}) / d(dx_k) for the map above, from state x with the sample held over dt.
ErrMat transition_matrix(const Nominal& x, const Vec3& acc, const Vec3& gyro, double dt);

// Discrete process noise over dt: continuous densities integrated (white accelerometer noise
// enters v with variance s^2 dt and p with s^2 dt^3 / 3, and so on); `slots` bias slots active.
ErrMat process_noise(const Nominal& x, double dt, const ImuNoiseDensities& n, const ParameterWalks& w,
                     int slots);

// P' = F P F^T + Q with F and Q as above (x: the state at the step's start), using F's block
// structure: only the rows and columns of p, v and th change.
void propagate_covariance(ErrMat& P, const Nominal& x, const Vec3& acc, const Vec3& gyro, double dt,
                          const ImuNoiseDensities& n, const ParameterWalks& w, int slots);
// The same with the step's attitude terms already formed (step_attitude(x, gyro, dt)).
void propagate_covariance(ErrMat& P, const Nominal& x, const StepAttitude& att, const Vec3& acc, double dt,
                          const ImuNoiseDensities& n, const ParameterWalks& w, int slots);

}  // namespace uwbfuse::fusion::state
