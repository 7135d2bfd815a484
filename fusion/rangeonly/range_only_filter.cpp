#include "fusion/rangeonly/range_only_filter.h"

#include <algorithm>
#include <bit>
#include <cmath>

namespace uwbfuse::fusion::rangeonly {

void RangeOnlyFilter::initialise(double t, const Vec3& p, const Mat3& p_cov, const ekf::ConstantVelocityConfig& c,
                                 const AnchorPlane& plane) {
  cfg_ = c;
  t_ = t;
  x_.setZero();
  x_.head<3>() = p;
  P_.setZero();
  P_.topLeftCorner<3, 3>() = p_cov;
  P_(2, 2) = std::max(P_(2, 2), c.height_sigma * c.height_sigma);
  const double sv = c.range_init_sigma_velocity, svz = std::min(sv, 0.1);
  P_.diagonal().segment<3>(3) << sv * sv, sv * sv, svz * svz;
  // Offsets not estimated: their variance stays 0, so no range update moves them.
  const double so = c.estimate_anchor_offsets ? c.offset_init_sigma : 0.0;
  P_.diagonal().tail<kMaxAnchors>().setConstant(so * so);
  initialised_ = true;
  plane_ = plane;
  side_ = 0.0;
  if (plane_.valid) {
    side_ = c.plane_side != 0 ? (c.plane_side > 0 ? 1.0 : -1.0) : (plane_.signed_distance(p) >= 0.0 ? 1.0 : -1.0);
    keep_side();
  }
  rejections_ = 0;
  window_ = 0;
  window_n_ = 0;
  reopenings_ = 0;
}

void RangeOnlyFilter::reseed(double t, const Vec3& p, const Mat3& p_cov) {
  const double side = side_;
  const int resets = resets_;
  const Eigen::Matrix<double, kMaxAnchors, 1> offsets = x_.tail<kMaxAnchors>();
  initialise(t, p, p_cov, cfg_, plane_);
  x_.tail<kMaxAnchors>() = offsets;  // the offsets belong to the anchors, not to the lost track
  side_ = side;
  keep_side();
  resets_ = resets + 1;
}

void RangeOnlyFilter::predict(double t) {
  const double dt = t - t_;
  last_dt_ = 0.0;
  if (!initialised_ || !(dt > 0.0)) return;
  last_dt_ = dt;
  // F = [I dt*I 0; 0 I 0; 0 0 I]: P <- F P F^T as row and column operations (no 14x14 product).
  x_.head<3>() += dt * x_.segment<3>(3);
  P_.topRows<3>() += dt * P_.middleRows<3>(3);
  P_.leftCols<3>() += dt * P_.middleCols<3>(3);
  // White acceleration of density q per axis: [dt^3/3 dt^2/2; dt^2/2 dt] q; offsets: random walk.
  for (int i = 0; i < 3; ++i) {
    const double q = i == 2 ? cfg_.range_vertical_accel_psd : cfg_.range_accel_psd;
    P_(i, i) += q * dt * dt * dt / 3.0;
    P_(i, i + 3) += q * dt * dt / 2.0;
    P_(i + 3, i) += q * dt * dt / 2.0;
    P_(i + 3, i + 3) += q * dt;
  }
  if (cfg_.estimate_anchor_offsets) P_.diagonal().tail<kMaxAnchors>().array() += cfg_.offset_psd * dt;
  t_ = t;
}

ekf::UpdateResult RangeOnlyFilter::update_range(const Vec3& anchor, int index, double d, double sigma) {
  const Vec3 diff = x_.head<3>() - anchor;
  const double rho = diff.norm();
  if (!(rho > 1e-9) || !std::isfinite(d)) return {};  // on the anchor: no direction to correct
  Eigen::Matrix<double, 1, kN> H = Eigen::Matrix<double, 1, kN>::Zero();
  H.head<3>() = (diff / rho).transpose();
  const bool has_offset = index >= 0 && index < kMaxAnchors;
  if (has_offset) H(6 + index) = 1.0;
  Eigen::Matrix<double, 1, 1> r, R;
  r << d - rho - (has_offset ? x_(6 + index) : 0.0);
  R << sigma * sigma;
  const ekf::UpdateResult res = ekf::linear_kalman_update<kN, 1>(x_, P_, r, H, R, cfg_.range_gate);
  const int w = std::clamp(cfg_.range_window, 1, 32);
  window_ = ((window_ << 1) | (res.accepted ? 0u : 1u)) & (w == 32 ? ~0u : (1u << w) - 1u);
  window_n_ = std::min(window_n_ + 1, w);
  const int rejected_in_window = std::popcount(window_);
  if (res.accepted) {
    rejections_ = 0;
    keep_side();
  } else {
    ++rejections_;
  }
  if (window_n_ == w && 4 * rejected_in_window <= w) reopenings_ = 0;  // a healthy window
  if (rejections_ >= cfg_.max_consecutive_range_rejections || (window_n_ == w && 2 * rejected_in_window >= w))
    reopen();
  return res;
}

void RangeOnlyFilter::reopen() {
  // The ranges disagree with the prediction for too long (an outlier burst, or the tag
  // manoeuvred): reopen position and velocity around the current state, cutting their
  // correlations, so the next ranges are accepted and pull the state back. The offsets keep
  // their own variance.
  const double sp = cfg_.recovery_sigma_position, sv = cfg_.recovery_sigma_velocity;
  const double sz = std::sqrt(P_(2, 2)), svz = std::min(sv, 0.1);
  P_.topRows<6>().setZero();
  P_.leftCols<6>().setZero();
  P_.diagonal().head<6>() << sp * sp, sp * sp, sz * sz, sv * sv, sv * sv, svz * svz;
  rejections_ = 0;
  window_ = 0;
  window_n_ = 0;
  ++reopenings_;
  ++resets_;
}

void RangeOnlyFilter::keep_side() {
  if (side_ == 0.0) return;
  // Coplanar anchors measure the mirror image exactly as well as the tag: a state that crossed
  // the plane is reflected back (position and velocity).
  const double s = plane_.signed_distance(x_.head<3>());
  if (s * side_ < 0.0) {
    x_.head<3>() -= 2.0 * s * plane_.normal;
    x_.segment<3>(3) -= 2.0 * plane_.normal.dot(x_.segment<3>(3)) * plane_.normal;
    ++reflections_;
  }
}

void RangeOnlyFilter::update_height(double h) {
  Eigen::Matrix<double, 1, kN> H = Eigen::Matrix<double, 1, kN>::Zero();
  H(2) = 1.0;
  Eigen::Matrix<double, 1, 1> r, R;
  r << h - x_(2);
  R << cfg_.height_sigma * cfg_.height_sigma;
  ekf::linear_kalman_update<kN, 1>(x_, P_, r, H, R, 0.0);
}

}  // namespace uwbfuse::fusion::rangeonly
