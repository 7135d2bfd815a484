#pragma once
// Tightly coupled UWB update: one raw range d = |p + R l - a| + c + n per anchor, with c the
// tag's common range offset (state) and l the antenna's lever arm (lever_arm.h):
// H = [u^T 0 -u^T R [l]x 0 0 1] with u the unit vector from the anchor to the antenna. Gating
// one range at a time rejects a single NLOS range while keeping the others, which the loose
// update cannot. With c not estimated (zero, zero variance) H's last entry changes nothing.
#include "fusion/ekf/lever_arm.h"
#include "fusion/ekf/update/kalman_update.h"

namespace uwbfuse::fusion::ekf {

namespace detail {
// H from the antenna's offset from the anchor (diff, its length rho > 0), computed once per update.
inline Eigen::Matrix<double, 1, kErr> range_jacobian_at(const Nominal& x, const Vec3& diff, double rho,
                                                        const Vec3& lever) {
  Eigen::Matrix<double, 1, kErr> H = Eigen::Matrix<double, 1, kErr>::Zero();
  const Vec3 u = diff / rho;
  H.block<1, 3>(0, kP) = u.transpose();
  if (!lever.isZero()) H.block<1, 3>(0, kTh) = u.transpose() * antenna_attitude_jacobian(x, lever);
  H(0, kC) = 1.0;
  return H;
}
}  // namespace detail

inline Eigen::Matrix<double, 1, kErr> range_jacobian(const Nominal& x, const Vec3& anchor,
                                                     const Vec3& lever = Vec3::Zero()) {
  const Vec3 diff = antenna_position(x, lever) - anchor;
  const double rho = diff.norm();
  if (rho > 1e-9) return detail::range_jacobian_at(x, diff, rho, lever);
  Eigen::Matrix<double, 1, kErr> H = Eigen::Matrix<double, 1, kErr>::Zero();
  H(0, kC) = 1.0;
  return H;
}

inline UpdateResult update_range(State& s, const Vec3& anchor, double d, double sigma, double gate,
                                 const Vec3& lever = Vec3::Zero()) {
  const Vec3 diff = antenna_position(s.x, lever) - anchor;
  const double rho = diff.norm();
  if (rho < 1e-9) return {};  // on the anchor: the range has no direction to correct
  Eigen::Matrix<double, 1, 1> r, R;
  r << d - rho - s.x.c;
  R << sigma * sigma;
  return kalman_update<1>(s, r, detail::range_jacobian_at(s.x, diff, rho, lever), R, gate);
}

}  // namespace uwbfuse::fusion::ekf
