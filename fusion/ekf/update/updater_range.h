#pragma once
// Tightly coupled UWB update: one raw range d = |p - a| + c + n per anchor, with c the tag's
// common range offset (state), H = [u^T 0 0 0 0 1] with u the unit vector from the anchor to
// the tag. Gating one range at a time rejects a single NLOS range while keeping the others,
// which the loose update cannot. With c not estimated (zero, zero variance) H's last entry
// changes nothing.
#include "fusion/ekf/update/kalman_update.h"

namespace uwbfuse::fusion::ekf {

inline Eigen::Matrix<double, 1, kErr> range_jacobian(const Nominal& x, const Vec3& anchor) {
  Eigen::Matrix<double, 1, kErr> H = Eigen::Matrix<double, 1, kErr>::Zero();
  const Vec3 diff = x.p - anchor;
  const double rho = diff.norm();
  if (rho > 1e-9) H.block<1, 3>(0, kP) = (diff / rho).transpose();
  H(0, kC) = 1.0;
  return H;
}

inline UpdateResult update_range(State& s, const Vec3& anchor, double d, double sigma, double gate) {
  const double rho = (s.x.p - anchor).norm();
  if (rho < 1e-9) return {};  // on the anchor: the range has no direction to correct
  Eigen::Matrix<double, 1, 1> r, R;
  r << d - rho - s.x.c;
  R << sigma * sigma;
  return kalman_update<1>(s, r, range_jacobian(s.x, anchor), R, gate);
}

}  // namespace uwbfuse::fusion::ekf
