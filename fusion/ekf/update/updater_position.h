#pragma once
// Loosely coupled UWB update (the paper's): the UWB-only fix is a direct measurement of the
// antenna's position, z = p + R l + n, H = [I 0 -R[l]x 0 0] (lever_arm.h; the paper's l = 0).
// With coplanar anchors only x, y are measured.
// With the tag's range offset c a state, a fix of offset ranges is z = h(p + R l, c) + n instead
// (FixModel in range_offset.h, made at the antenna): H holds dh/dp in p's columns, dh/dp R[l]x
// in the attitude's and dh/dc in c's.
#include "fusion/ekf/lever_arm.h"
#include "fusion/ekf/update/kalman_update.h"

namespace uwbfuse::fusion::ekf {

inline Eigen::Matrix<double, 2, kErr> position_xy_jacobian(const Nominal& x = {},
                                                           const Vec3& lever = Vec3::Zero()) {
  return antenna_jacobian(x, lever).topRows<2>();
}

// z: measured x, y (m); R: its covariance (m^2).
inline UpdateResult update_position_xy(State& s, const Eigen::Vector2d& z, const Eigen::Matrix2d& R,
                                       double gate, const Vec3& lever = Vec3::Zero()) {
  const Eigen::Vector2d r = z - antenna_position(s.x, lever).head<2>();
  return kalman_update<2>(s, r, position_xy_jacobian(s.x, lever), R, gate);
}

// z predicted as h (at the antenna) with Jacobians dh_dp (over the antenna's x, y) and dh_dc
// (over c).
inline UpdateResult update_fix_xy(State& s, const Eigen::Vector2d& z, const Eigen::Matrix2d& R,
                                  double gate, const Eigen::Vector2d& h, const Eigen::Matrix2d& dh_dp,
                                  const Eigen::Vector2d& dh_dc, const Vec3& lever = Vec3::Zero()) {
  Eigen::Matrix<double, 2, kErr> H = dh_dp * position_xy_jacobian(s.x, lever);
  H.col(kC) = dh_dc;
  return kalman_update<2>(s, Eigen::Vector2d(z - h), H, R, gate);
}

inline UpdateResult update_position_3d(State& s, const Vec3& z, const Mat3& R, double gate,
                                       const Vec3& lever = Vec3::Zero()) {
  return kalman_update<3>(s, Vec3(z - antenna_position(s.x, lever)), antenna_jacobian(s.x, lever), R, gate);
}

}  // namespace uwbfuse::fusion::ekf
