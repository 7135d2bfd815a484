#pragma once
// The UWB/IMU filter's state, in one declared layout (docs/fusion.md, "State"). Error-state form
// (Sola, "Quaternion kinematics for the error-state Kalman filter", 2017, local attitude error):
// the nominal state x and the covariance P of the error dx, true = x (+) dx.
//   p   position of the IMU in the anchors' frame (z up), m
//   v   velocity in the anchors' frame, m/s
//   q   attitude, body -> world (v_w = R(q) v_b)
//   ba  accelerometer bias, m/s^2 (body);  bg  gyroscope bias, rad/s (body)
//   td  IMU time offset, s: an IMU sample stamped t shows the motion at UWB time t - td
//   c   the tag's common range offset, m (its uncalibrated antenna delay: every range reads +c)
//   b   per-anchor range biases, m, one slot per anchor the tag ranges (BiasSlots): a range to
//       anchor k reads |antenna - a_k| + c + b_slot(k)
// Error state dx = [dp dv dth dba dbg dtd dc db]; the true attitude is q (x) Exp(dth). Every
// error but dth is additive. Only StateHelper (state_helper.h) changes P.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::state {

inline constexpr int kP = 0, kV = 3, kTh = 6, kBa = 9, kBg = 12;  // the inertial core
inline constexpr int kCore = 15;  // p v th ba bg: the states the IMU's dynamics move
inline constexpr int kTd = 15, kC = 16, kB = 17;
inline constexpr int kDim = kB + kMaxAnchors;  // 25

using Quat = Eigen::Quaterniond;
using ErrVec = Eigen::Matrix<double, kDim, 1>;
using ErrMat = Eigen::Matrix<double, kDim, kDim>;
using BiasVec = Eigen::Matrix<double, kMaxAnchors, 1>;

struct Nominal {
  double t = 0.0;  // s, on the IMU's clock (stamps as they arrive)
  Vec3 p = Vec3::Zero();
  Vec3 v = Vec3::Zero();
  Quat q = Quat::Identity();
  Vec3 ba = Vec3::Zero();
  Vec3 bg = Vec3::Zero();
  double td = 0.0;  // s
  double c = 0.0;   // m
  BiasVec b = BiasVec::Zero();  // m
};

struct ImuState {
  Nominal x;
  ErrMat P = ErrMat::Identity();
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
  return Quat(Eigen::AngleAxisd(a, th / a));
}

// Log: unit quaternion -> rotation vector (rad), shortest rotation.
inline Vec3 quat_log(const Quat& q_in) {
  const Quat q = q_in.w() < 0 ? Quat(-q_in.w(), -q_in.x(), -q_in.y(), -q_in.z()) : q_in;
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

// P = (P + P^T) / 2, exactly symmetric (written out: Eigen does not guard the aliasing of
// `P = 0.5 * (P + P.transpose())` in release builds).
template <int N>
inline void symmetrize(Eigen::Matrix<double, N, N>& P) {
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < j; ++i) P(i, j) = P(j, i) = 0.5 * (P(i, j) + P(j, i));
}

// x (+) dx.
inline void inject(Nominal& x, const ErrVec& dx) {
  x.p += dx.segment<3>(kP);
  x.v += dx.segment<3>(kV);
  x.q = (x.q * quat_exp(dx.segment<3>(kTh))).normalized();
  x.ba += dx.segment<3>(kBa);
  x.bg += dx.segment<3>(kBg);
  x.td += dx(kTd);
  x.c += dx(kC);
  x.b += dx.segment<kMaxAnchors>(kB);
}

// y (-) x: the error that takes x to y (inject's inverse; the smoother and the tests use it).
inline ErrVec difference(const Nominal& y, const Nominal& x) {
  ErrVec d;
  d.segment<3>(kP) = y.p - x.p;
  d.segment<3>(kV) = y.v - x.v;
  d.segment<3>(kTh) = quat_log(x.q.conjugate() * y.q);
  d.segment<3>(kBa) = y.ba - x.ba;
  d.segment<3>(kBg) = y.bg - x.bg;
  d(kTd) = y.td - x.td;
  d(kC) = y.c - x.c;
  d.segment<kMaxAnchors>(kB) = y.b - x.b;
  return d;
}

}  // namespace uwbfuse::fusion::state
