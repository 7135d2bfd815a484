#pragma once
// Error-state EKF state: the nominal (full) state and the covariance of the 16-dim error
// (Sola, "Quaternion kinematics for the error-state Kalman filter", 2017, local attitude error).
//   p  position of the IMU in the anchors' frame (z up), m
//   v  velocity in the anchors' frame, m/s
//   q  attitude, body -> world (v_w = R(q) v_b)
//   ba accelerometer bias, m/s^2 (body);  bg gyroscope bias, rad/s (body)
//   c  the tag's common range offset, m: every raw range reads |p - a| + c (an uncalibrated tag
//      antenna delay). Additive; only the tight range update observes it.
// Error state dx = [dp dv dth dba dbg dc]; the true attitude is q (x) Exp(dth).
// Optional augmentation (AnchorBiases, off unless enabled): per-anchor range biases b_k, so a raw
// range to anchor k reads |p + R l - a_k| + c + b_k. Kept outside the 16-state ErrMat (its own
// cross-covariance and covariance blocks) so the default filter pays nothing for it.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::ekf {

inline constexpr int kErr = 16;
inline constexpr int kP = 0, kV = 3, kTh = 6, kBa = 9, kBg = 12, kC = 15;  // offsets in dx

using Quat = Eigen::Quaterniond;
using ErrVec = Eigen::Matrix<double, kErr, 1>;
using ErrMat = Eigen::Matrix<double, kErr, kErr>;

struct Nominal {
  double t = 0.0;  // s
  Vec3 p = Vec3::Zero();
  Vec3 v = Vec3::Zero();
  Quat q = Quat::Identity();
  Vec3 ba = Vec3::Zero();
  Vec3 bg = Vec3::Zero();
  double c = 0.0;  // m
};

// The per-anchor range biases b_k (m) and their covariance with the error state: the augmented
// covariance is [P cross; cross^T Pb]. n = 0 (the default): not estimated, every update and
// propagation is exactly the 16-state filter's. Slots k >= n stay zero with zero variance.
// The b_k are additive (their reset Jacobian is the identity), constants with a tiny random walk.
using BiasVec = Eigen::Matrix<double, kMaxAnchors, 1>;
using BiasMat = Eigen::Matrix<double, kMaxAnchors, kMaxAnchors>;
using BiasCross = Eigen::Matrix<double, kErr, kMaxAnchors>;
inline constexpr int kAug = kErr + kMaxAnchors;  // the augmented error state's dimension

struct AnchorBiases {
  int n = 0;                            // estimated biases (anchors 0 .. n-1); 0 = off
  BiasVec b = BiasVec::Zero();          // m
  BiasCross cross = BiasCross::Zero();  // cov(dx, db), m-based units of dx times m
  BiasMat P = BiasMat::Zero();          // cov(db), m^2
};

struct State {
  Nominal x;
  ErrMat P = ErrMat::Identity();
  AnchorBiases bias;  // off (n = 0) unless ImuEkfConfig::anchor_biases > 0
};

inline Mat3 skew(const Vec3& w) {
  Mat3 m;
  m << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return m;
}

// Exp: rotation vector (rad) -> unit quaternion.
inline Quat quat_exp(const Vec3& th) {
  const double a = th.norm();
  if (a < 1e-12) return Quat(1.0, 0.5 * th.x(), 0.5 * th.y(), 0.5 * th.z()).normalized();
  const Vec3 ax = th / a;
  return Quat(Eigen::AngleAxisd(a, ax));
}

// Log: unit quaternion -> rotation vector (rad), shortest rotation.
inline Vec3 quat_log(const Quat& q_in) {
  Quat q = q_in.w() < 0 ? Quat(-q_in.w(), -q_in.x(), -q_in.y(), -q_in.z()) : q_in;
  const Vec3 v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;
  return 2.0 * std::atan2(s, q.w()) * v / s;
}

// Right Jacobian of SO(3): Exp(th + d) ~= Exp(th) Exp(Jr(th) d).
inline Mat3 right_jacobian(const Vec3& th) {
  const double a = th.norm();
  if (a < 1e-6) return Mat3::Identity() - 0.5 * skew(th);
  const Mat3 K = skew(th);
  return Mat3::Identity() - (1.0 - std::cos(a)) / (a * a) * K + (a - std::sin(a)) / (a * a * a) * K * K;
}

// P = (P + P^T) / 2, exactly symmetric. (Written out: `P = 0.5 * (P + P.transpose())` reads P
// while overwriting it, which Eigen does not guard against in release builds.)
template <int N>
inline void symmetrize(Eigen::Matrix<double, N, N>& P) {
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < j; ++i) P(i, j) = P(j, i) = 0.5 * (P(i, j) + P(j, i));
}

// x (+) dx: applies an error-state correction to the nominal state.
inline void inject(Nominal& x, const ErrVec& dx) {
  x.p += dx.segment<3>(kP);
  x.v += dx.segment<3>(kV);
  x.q = (x.q * quat_exp(dx.segment<3>(kTh))).normalized();
  x.ba += dx.segment<3>(kBa);
  x.bg += dx.segment<3>(kBg);
  x.c += dx(kC);
}

// y (-) x: the error state that takes x to y (inverse of inject, for tests and diagnostics).
inline ErrVec difference(const Nominal& y, const Nominal& x) {
  ErrVec d;
  d.segment<3>(kP) = y.p - x.p;
  d.segment<3>(kV) = y.v - x.v;
  d.segment<3>(kTh) = quat_log(x.q.conjugate() * y.q);
  d.segment<3>(kBa) = y.ba - x.ba;
  d.segment<3>(kBg) = y.bg - x.bg;
  d(kC) = y.c - x.c;
  return d;
}

}  // namespace uwbfuse::fusion::ekf
