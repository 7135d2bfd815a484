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

// Covariance of the antenna position (m^2): H P H^T with H the rows above, in blocks (only p and
// th enter).
inline Mat3 antenna_covariance(const ImuState& s, const Vec3& lever) {
  if (lever.isZero()) return s.P.block<3, 3>(kP, kP);
  const Mat3 A = antenna_attitude_jacobian(s.x, lever);
  const Mat3 C = s.P.block<3, 3>(kP, kP) + A * s.P.block<3, 3>(kTh, kP) + s.P.block<3, 3>(kP, kTh) * A.transpose() +
                 A * s.P.block<3, 3>(kTh, kTh) * A.transpose();
  return 0.5 * (C + C.transpose());
}

// The antenna at time t on the UWB clock, as the range model sees it (updater_range.h): D = t -
// x.t + x.td seconds after the state, to first order in D. A fix stamped t must report this, not
// the state's own instant: with the IMU's stamps tens of ms late, that would lag by v D.
inline double seconds_after_state(const Nominal& x, double t) { return t - x.t + x.td; }

inline Vec3 antenna_position_at(const Nominal& x, const Vec3& lever, double t) {
  return antenna_position(x, lever) + x.v * seconds_after_state(x, t);
}

// H P H^T with H = [I, D I, A, v] on p, v, th and td (A = d antenna / d th), in blocks: only
// those ten states enter.
inline Mat3 antenna_covariance_at(const ImuState& s, const Vec3& lever, double t) {
  const double D = seconds_after_state(s.x, t);
  const Mat3 A = antenna_attitude_jacobian(s.x, lever);
  const Vec3& v = s.x.v;
  const auto& P = s.P;
  // M = H P restricted to the columns p, v, th (9) and td (1).
  const Eigen::Matrix<double, 3, 9> M = P.block<3, 9>(kP, kP) + D * P.block<3, 9>(kV, kP) +
                                        A * P.block<3, 9>(kTh, kP) + v * P.block<1, 9>(kTd, kP);
  const Vec3 Mtd = P.block<3, 1>(kP, kTd) + D * P.block<3, 1>(kV, kTd) + A * P.block<3, 1>(kTh, kTd) + v * P(kTd, kTd);
  const Mat3 C = M.leftCols<3>() + D * M.middleCols<3>(3) + M.rightCols<3>() * A.transpose() + Mtd * v.transpose();
  return 0.5 * (C + C.transpose());
}

}  // namespace uwbfuse::fusion::state
