#pragma once
// The tag's UWB antenna is not at the IMU: it sits at the lever arm l (IMU body frame, m), so
// at p + R(q) l in the world. Every UWB measurement (a range, a fix, the known tag height) is of
// the antenna, while the filter's p is the IMU's; without l a turn in place moves the antenna
// on a circle the IMU does not feel. With the attitude error q (x) Exp(dth):
//   d(p + R Exp(dth) l) / d dth = -R [l]x.
#include "fusion/state/imu_state.h"

namespace uwbfuse::fusion::state {

inline Vec3 antenna_position(const Nominal& x, const Vec3& lever) { return x.p + x.q * lever; }

// d antenna / d dth (3 x 3); zero for a zero lever arm.
inline Mat3 antenna_attitude_jacobian(const Nominal& x, const Vec3& lever) {
  return -(x.q.toRotationMatrix() * skew(lever));
}

// The antenna position's dependence on the whole error state: [I 0 -R[l]x 0 ...].
inline Eigen::Matrix<double, 3, kDim> antenna_jacobian(const Nominal& x, const Vec3& lever) {
  Eigen::Matrix<double, 3, kDim> H = Eigen::Matrix<double, 3, kDim>::Zero();
  H.block<3, 3>(0, kP).setIdentity();
  H.block<3, 3>(0, kTh) = antenna_attitude_jacobian(x, lever);
  return H;
}

// Covariance of the antenna position (m^2): H P H^T with H the rows above.
inline Mat3 antenna_covariance(const ImuState& s, const Vec3& lever) {
  if (lever.isZero()) return s.P.block<3, 3>(kP, kP);
  const Eigen::Matrix<double, 3, kDim> H = antenna_jacobian(s.x, lever);
  return H * s.P * H.transpose();
}

// The antenna at time t on the UWB clock, as the range model sees it (updater_range.h): D = t -
// x.t + x.td seconds after the state, to first order in D. A fix stamped t must report this, not
// the state's own instant: with the IMU's stamps tens of ms late, that would lag by v D.
inline double seconds_after_state(const Nominal& x, double t) { return t - x.t + x.td; }

inline Vec3 antenna_position_at(const Nominal& x, const Vec3& lever, double t) {
  return antenna_position(x, lever) + x.v * seconds_after_state(x, t);
}

// Only p, v, th (contiguous) and td enter: the product is taken over those ten states.
inline Mat3 antenna_covariance_at(const ImuState& s, const Vec3& lever, double t) {
  static_assert(kV == kP + 3 && kTh == kP + 6, "p, v, th are contiguous");
  Eigen::Matrix<double, 3, 10> H;
  H.block<3, 3>(0, 0).setIdentity();
  H.block<3, 3>(0, 3) = seconds_after_state(s.x, t) * Mat3::Identity();
  H.block<3, 3>(0, 6) = antenna_attitude_jacobian(s.x, lever);
  H.col(9) = s.x.v;
  Eigen::Matrix<double, 10, 10> Ps;
  Ps.topLeftCorner<9, 9>() = s.P.block<9, 9>(kP, kP);
  Ps.block<9, 1>(0, 9) = s.P.block<9, 1>(kP, kTd);
  Ps.block<1, 9>(9, 0) = s.P.block<1, 9>(kTd, kP);
  Ps(9, 9) = s.P(kTd, kTd);
  return H * Ps * H.transpose();
}

}  // namespace uwbfuse::fusion::state
