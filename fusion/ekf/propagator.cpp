#include "fusion/ekf/propagator.h"

namespace uwbfuse::fusion::ekf {
namespace {

// The non-identity blocks of F (rows/columns p v th ba bg; c is untouched). Everything else in F
// is I or 0, so F P F^T is done block by block: ~1/4 of the work of two dense products (see
// docs/benchmarks.md), with exactly the same F.
struct TransitionBlocks {
  double dt;
  Mat3 p_th, p_ba;   // dp' / dth, dp' / dba
  Mat3 v_th, v_ba;   // dv' / dth, dv' / dba
  Mat3 th_th, th_bg; // dth' / dth, dth' / dbg
};

TransitionBlocks transition_blocks(const Nominal& x, const Vec3& acc, const Vec3& gyro, double dt) {
  const Mat3 R = x.q.toRotationMatrix();
  const Vec3 f = acc - x.ba;
  const Vec3 wdt = (gyro - x.bg) * dt;
  TransitionBlocks b;
  b.dt = dt;
  b.v_th = -R * skew(f) * dt;
  b.v_ba = -R * dt;
  b.p_th = -0.5 * R * skew(f) * dt * dt;
  b.p_ba = -0.5 * R * dt * dt;
  b.th_th = quat_exp(wdt).toRotationMatrix().transpose();
  b.th_bg = -right_jacobian(wdt) * dt;
  return b;
}

void add_process_noise(ErrMat& P, const Nominal& x, double dt, const ImuNoiseDensities& n,
                       double range_offset_rw) {
  const Mat3 R = x.q.toRotationMatrix();
  // Accelerometer white noise is body-frame; it reaches p and v rotated into the world.
  const Mat3 Sa = R * n.accel_white.cwiseAbs2().asDiagonal() * R.transpose();
  P.block<3, 3>(kP, kP) += Sa * (dt * dt * dt / 3.0);
  P.block<3, 3>(kP, kV) += Sa * (dt * dt / 2.0);
  P.block<3, 3>(kV, kP) += Sa * (dt * dt / 2.0);
  P.block<3, 3>(kV, kV) += Sa * dt;
  P.block<3, 3>(kTh, kTh).diagonal() += n.gyro_white.cwiseAbs2() * dt;
  P.block<3, 3>(kBa, kBa).diagonal() += n.accel_bias_rw.cwiseAbs2() * dt;
  P.block<3, 3>(kBg, kBg).diagonal() += n.gyro_bias_rw.cwiseAbs2() * dt;
  P(kC, kC) += range_offset_rw * range_offset_rw * dt;
}

// Products are lazy (coefficient-based): Eigen would send these 15x3x3 shapes to its general
// GEMM kernel, whose packing costs more than the arithmetic at this size.
// out = F * in, using the block structure (rows ba, bg, c of F are identity rows).
void left_multiply(const TransitionBlocks& b, const ErrMat& in, ErrMat& out) {
  out.middleRows<3>(kP).noalias() = in.middleRows<3>(kP) + b.dt * in.middleRows<3>(kV);
  out.middleRows<3>(kP).noalias() += b.p_th.lazyProduct(in.middleRows<3>(kTh));
  out.middleRows<3>(kP).noalias() += b.p_ba.lazyProduct(in.middleRows<3>(kBa));
  out.middleRows<3>(kV) = in.middleRows<3>(kV);
  out.middleRows<3>(kV).noalias() += b.v_th.lazyProduct(in.middleRows<3>(kTh));
  out.middleRows<3>(kV).noalias() += b.v_ba.lazyProduct(in.middleRows<3>(kBa));
  out.middleRows<3>(kTh).noalias() = b.th_th.lazyProduct(in.middleRows<3>(kTh));
  out.middleRows<3>(kTh).noalias() += b.th_bg.lazyProduct(in.middleRows<3>(kBg));
  out.middleRows<7>(kBa) = in.middleRows<7>(kBa);
}

// out = in * F^T.
void right_multiply_transpose(const TransitionBlocks& b, const ErrMat& in, ErrMat& out) {
  out.middleCols<3>(kP).noalias() = in.middleCols<3>(kP) + b.dt * in.middleCols<3>(kV);
  out.middleCols<3>(kP).noalias() += in.middleCols<3>(kTh).lazyProduct(b.p_th.transpose());
  out.middleCols<3>(kP).noalias() += in.middleCols<3>(kBa).lazyProduct(b.p_ba.transpose());
  out.middleCols<3>(kV) = in.middleCols<3>(kV);
  out.middleCols<3>(kV).noalias() += in.middleCols<3>(kTh).lazyProduct(b.v_th.transpose());
  out.middleCols<3>(kV).noalias() += in.middleCols<3>(kBa).lazyProduct(b.v_ba.transpose());
  out.middleCols<3>(kTh).noalias() = in.middleCols<3>(kTh).lazyProduct(b.th_th.transpose());
  out.middleCols<3>(kTh).noalias() += in.middleCols<3>(kBg).lazyProduct(b.th_bg.transpose());
  out.middleCols<7>(kBa) = in.middleCols<7>(kBa);
}

}  // namespace

void propagate_nominal(Nominal& x, const Vec3& acc, const Vec3& gyro, double dt, double gravity) {
  const Mat3 R = x.q.toRotationMatrix();
  const Vec3 a = R * (acc - x.ba) - Vec3(0.0, 0.0, gravity);
  x.p += x.v * dt + 0.5 * a * dt * dt;
  x.v += a * dt;
  x.q = (x.q * quat_exp((gyro - x.bg) * dt)).normalized();
  x.t += dt;
}

ErrMat transition_matrix(const Nominal& x, const Vec3& acc, const Vec3& gyro, double dt) {
  const TransitionBlocks b = transition_blocks(x, acc, gyro, dt);
  ErrMat F = ErrMat::Identity();
  F.block<3, 3>(kP, kV) = Mat3::Identity() * dt;
  F.block<3, 3>(kP, kTh) = b.p_th;
  F.block<3, 3>(kP, kBa) = b.p_ba;
  F.block<3, 3>(kV, kTh) = b.v_th;
  F.block<3, 3>(kV, kBa) = b.v_ba;
  F.block<3, 3>(kTh, kTh) = b.th_th;
  F.block<3, 3>(kTh, kBg) = b.th_bg;
  return F;
}

ErrMat process_noise(const Nominal& x, double dt, const ImuNoiseDensities& n,
                     double range_offset_rw) {
  ErrMat Q = ErrMat::Zero();
  add_process_noise(Q, x, dt, n, range_offset_rw);
  return Q;
}

void propagate(State& s, const Vec3& acc, const Vec3& gyro, double dt, double gravity,
               const ImuNoiseDensities& n, double range_offset_rw) {
  const TransitionBlocks b = transition_blocks(s.x, acc, gyro, dt);
  ErrMat FP;
  left_multiply(b, s.P, FP);
  right_multiply_transpose(b, FP, s.P);
  add_process_noise(s.P, s.x, dt, n, range_offset_rw);  // Q uses the attitude at the step's start
  propagate_nominal(s.x, acc, gyro, dt, gravity);
  symmetrize(s.P);
}

void propagate_anchor_biases(AnchorBiases& ab, const Nominal& x, const Vec3& acc, const Vec3& gyro, double dt,
                             double anchor_bias_rw) {
  if (ab.n <= 0) return;
  // The b_k are constants with a random walk: F is the identity on them and Q has no cross
  // terms, so the cross block is F * cross and only Pb's diagonal grows.
  // The dense F, not left_multiply: a second caller made GCC stop inlining left_multiply into
  // propagate(), +2.6 % instructions per predict with the biases off (callgrind). Lazy product:
  // 16 x 16 x 8 is too small for Eigen's GEMM kernel.
  const BiasCross cross = transition_matrix(x, acc, gyro, dt).lazyProduct(ab.cross);
  ab.cross = cross;
  ab.P.diagonal().head(ab.n).array() += anchor_bias_rw * anchor_bias_rw * dt;
}

}  // namespace uwbfuse::fusion::ekf
