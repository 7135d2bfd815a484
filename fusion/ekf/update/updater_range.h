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

// With per-anchor biases (s.bias.n > 0): d = |p + R l - a_k| + c + b_k + n for anchor number
// `index`, H = [range_jacobian, e_index] on the augmented state. Ranges alone see only c + b_k
// (adding x to c and subtracting it from every b_k changes no range): the priors split them,
// b_k's small (the anchors' calibration residual) and c's wide (an uncalibrated tag), so a
// shift common to all anchors goes to c and only the per-anchor differences to the b_k. An
// anchor without a bias slot (index outside 0 .. n-1) is the update above.
inline Eigen::Matrix<double, 1, kAug> range_jacobian_biased(const Nominal& x, const Vec3& anchor, int index,
                                                            const Vec3& lever = Vec3::Zero()) {
  Eigen::Matrix<double, 1, kAug> H = Eigen::Matrix<double, 1, kAug>::Zero();
  H.head<kErr>() = range_jacobian(x, anchor, lever);
  if (index >= 0 && index < kMaxAnchors) H(kErr + index) = 1.0;
  return H;
}

inline UpdateResult update_range(State& s, const Vec3& anchor, int index, double d, double sigma, double gate,
                                 const Vec3& lever = Vec3::Zero()) {
  if (index < 0 || index >= s.bias.n) return update_range(s, anchor, d, sigma, gate, lever);
  const Vec3 diff = antenna_position(s.x, lever) - anchor;
  const double rho = diff.norm();
  if (rho < 1e-9) return {};
  Eigen::Matrix<double, 1, 1> r, R;
  r << d - rho - s.x.c - s.bias.b(index);
  R << sigma * sigma;
  Eigen::Matrix<double, 1, kMaxAnchors> Hb = Eigen::Matrix<double, 1, kMaxAnchors>::Zero();
  Hb(index) = 1.0;
  return kalman_update_augmented<1>(s, r, detail::range_jacobian_at(s.x, diff, rho, lever), Hb, R, gate);
}

}  // namespace uwbfuse::fusion::ekf
