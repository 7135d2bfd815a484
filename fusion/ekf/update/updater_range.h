#pragma once
// Tightly coupled UWB update: one raw range d = |p + R l - a| + c + n per anchor, with c the
// tag's common range offset (state) and l the antenna's lever arm (lever_arm.h):
// H = [u^T 0 -u^T R [l]x 0 0 1] with u the unit vector from the anchor to the antenna. Gating
// one range at a time rejects a single NLOS range while keeping the others, which the loose
// update cannot. With c not estimated (zero, zero variance) H's last entry changes nothing.
#include "fusion/ekf/lever_arm.h"
#include "fusion/ekf/update/kalman_update.h"

namespace uwbfuse::fusion::ekf {

inline Eigen::Matrix<double, 1, kErr> range_jacobian(const Nominal& x, const Vec3& anchor,
                                                     const Vec3& lever = Vec3::Zero()) {
  Eigen::Matrix<double, 1, kErr> H = Eigen::Matrix<double, 1, kErr>::Zero();
  const Vec3 diff = antenna_position(x, lever) - anchor;
  const double rho = diff.norm();
  if (rho > 1e-9) {
    const Vec3 u = diff / rho;
    H.block<1, 3>(0, kP) = u.transpose();
    H.block<1, 3>(0, kTh) = u.transpose() * antenna_attitude_jacobian(x, lever);
  }
  H(0, kC) = 1.0;
  return H;
}

inline UpdateResult update_range(State& s, const Vec3& anchor, double d, double sigma, double gate,
                                 const Vec3& lever = Vec3::Zero()) {
  const double rho = (antenna_position(s.x, lever) - anchor).norm();
  if (rho < 1e-9) return {};  // on the anchor: the range has no direction to correct
  Eigen::Matrix<double, 1, 1> r, R;
  r << d - rho - s.x.c;
  R << sigma * sigma;
  return kalman_update<1>(s, r, range_jacobian(s.x, anchor, lever), R, gate);
}

}  // namespace uwbfuse::fusion::ekf
