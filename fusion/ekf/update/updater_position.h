#pragma once
// Loosely coupled UWB update (the paper's): the UWB-only fix is a direct measurement of the
// position, z = p + n, H = [I 0 0 0 0]. With coplanar anchors only x, y are measured.
// With the tag's range offset c a state, a fix of offset ranges is z = h(p, c) + n instead
// (FixModel in range_offset.h): H holds dh/dp in p's columns and dh/dc in c's.
#include "fusion/ekf/update/kalman_update.h"

namespace uwbfuse::fusion::ekf {

inline Eigen::Matrix<double, 2, kErr> position_xy_jacobian() {
  Eigen::Matrix<double, 2, kErr> H = Eigen::Matrix<double, 2, kErr>::Zero();
  H(0, kP) = 1.0;
  H(1, kP + 1) = 1.0;
  return H;
}

// z: measured x, y (m); R: its covariance (m^2).
inline UpdateResult update_position_xy(State& s, const Eigen::Vector2d& z, const Eigen::Matrix2d& R,
                                       double gate) {
  const Eigen::Vector2d r = z - s.x.p.head<2>();
  return kalman_update<2>(s, r, position_xy_jacobian(), R, gate);
}

// z predicted as h with Jacobians dh_dp (over p_x, p_y) and dh_dc (over c).
inline UpdateResult update_fix_xy(State& s, const Eigen::Vector2d& z, const Eigen::Matrix2d& R,
                                  double gate, const Eigen::Vector2d& h, const Eigen::Matrix2d& dh_dp,
                                  const Eigen::Vector2d& dh_dc) {
  Eigen::Matrix<double, 2, kErr> H = Eigen::Matrix<double, 2, kErr>::Zero();
  H.block<2, 2>(0, kP) = dh_dp;
  H.col(kC) = dh_dc;
  return kalman_update<2>(s, Eigen::Vector2d(z - h), H, R, gate);
}

inline UpdateResult update_position_3d(State& s, const Vec3& z, const Mat3& R, double gate) {
  Eigen::Matrix<double, 3, kErr> H = Eigen::Matrix<double, 3, kErr>::Zero();
  H.block<3, 3>(0, kP).setIdentity();
  return kalman_update<3>(s, Vec3(z - s.x.p), H, R, gate);
}

}  // namespace uwbfuse::fusion::ekf
