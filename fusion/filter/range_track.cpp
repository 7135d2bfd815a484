#include "fusion/filter/range_track.h"

#include <cmath>

#include "fusion/state/imu_state.h"

namespace uwbfuse::fusion::filter {

void RangeTrack::initialise(double t, const VecN& x, const MatN& P, const TrackConfig& c) {
  cfg_ = c;
  t_ = t;
  x_ = x;
  P_ = P;
  state::symmetrize(P_);
  last_dt_ = 0.0;
  initialised_ = true;
  ++generation_;
}

void RangeTrack::predict(double t) {
  const double dt = t - t_;
  last_dt_ = 0.0;
  if (!initialised_ || !(dt > 0.0)) return;
  last_dt_ = dt;
  // F = [I dt*I 0; 0 I 0; 0 0 I]: P <- F P F^T as row and column operations.
  x_.segment<3>(kP) += dt * x_.segment<3>(kV);
  P_.middleRows<3>(kP) += dt * P_.middleRows<3>(kV);
  P_.middleCols<3>(kP) += dt * P_.middleCols<3>(kV);
  for (int i = 0; i < 3; ++i) {
    const double q = i == 2 ? cfg_.accel_psd_vertical : cfg_.accel_psd_horizontal;
    P_(kP + i, kP + i) += q * dt * dt * dt / 3.0;
    P_(kP + i, kV + i) += q * dt * dt / 2.0;
    P_(kV + i, kP + i) += q * dt * dt / 2.0;
    P_(kV + i, kV + i) += q * dt;
  }
  P_(kC, kC) += cfg_.offset_rw * cfg_.offset_rw * dt;
  for (int k = 0; k < kMaxAnchors; ++k)
    if (P_(kB + k, kB + k) > 0.0) P_(kB + k, kB + k) += cfg_.bias_rw * cfg_.bias_rw * dt;
  t_ = t;
}

RangeTrack::MatN RangeTrack::last_transition() const {
  MatN F = MatN::Identity();
  F.block<3, 3>(kP, kV).diagonal().setConstant(last_dt_);
  return F;
}

update::RangeUpdateResult RangeTrack::update_range(const update::RangeObservation& o, const update::RobustConfig& rc,
                                                   const update::RangeUpdateOptions& opt) {
  auto model = [&](const VecN& dx, double& h, Eigen::Matrix<double, 1, kN>& H) {
    const VecN x = x_ + dx;
    const double D = o.t - t_;
    const Vec3 diff = x.segment<3>(kP) + D * x.segment<3>(kV) - o.anchor;
    const double rho = diff.norm();
    h = rho + x(kC) + (o.slot >= 0 ? x(kB + o.slot) : 0.0);
    H.setZero();
    H(kC) = 1.0;
    if (o.slot >= 0) H(kB + o.slot) = 1.0;
    if (rho < 1e-9) return;
    const Eigen::RowVector3d u = (diff / rho).transpose();
    H.segment<3>(kP) = u;
    H.segment<3>(kV) = D * u;
  };
  VecN dx;
  const double sigma = std::sqrt(o.sigma * o.sigma + cfg_.model_sigma * cfg_.model_sigma);
  const update::RangeUpdateResult r = update::robust_range_update<kN>(P_, o.d, sigma, rc, opt, kP, model, dx);
  if (r.accepted) {
    x_ += dx;
    state::symmetrize(P_);
  }
  return r;
}

core::UpdateResult RangeTrack::update_zero_velocity() {
  Eigen::Matrix<double, 3, kN> H = Eigen::Matrix<double, 3, kN>::Zero();
  H.block<3, 3>(0, kV).setIdentity();
  const Mat3 R = Mat3::Identity() * (cfg_.zupt_sigma * cfg_.zupt_sigma);
  const Vec3 r = -x_.segment<3>(kV);
  return core::linear_kalman_update<kN, 3>(x_, P_, r, H, R, core::kChi2_999[3]);
}

core::UpdateResult RangeTrack::update_height(double h) {
  Eigen::Matrix<double, 1, kN> H = Eigen::Matrix<double, 1, kN>::Zero();
  H(kP + 2) = 1.0;
  Eigen::Matrix<double, 1, 1> r, R;
  r << h - x_(kP + 2);
  R << cfg_.height_sigma * cfg_.height_sigma;
  return core::linear_kalman_update<kN, 1>(x_, P_, r, H, R, 0.0);
}

void RangeTrack::reopen(double sigma_position, double sigma_velocity) {
  const double sz = std::max(std::sqrt(P_(kP + 2, kP + 2)), sigma_position);
  P_.topRows<6>().setZero();
  P_.leftCols<6>().setZero();
  P_.diagonal().head<6>() << sigma_position * sigma_position, sigma_position * sigma_position, sz * sz,
      sigma_velocity * sigma_velocity, sigma_velocity * sigma_velocity,
      cfg_.init_sigma_vertical_velocity * cfg_.init_sigma_vertical_velocity;
  ++generation_;
}

void RangeTrack::inflate(double factor) {
  P_.topRows<6>() *= factor;
  P_.leftCols<6>() *= factor;
  ++generation_;
}

void RangeTrack::reflect(const Vec3& n, const Vec3& c) {
  const Mat3 J = Mat3::Identity() - 2.0 * n * n.transpose();
  x_.segment<3>(kP) = c + J * (x_.segment<3>(kP) - c);
  x_.segment<3>(kV) = J * x_.segment<3>(kV);
  for (int first : {kP, kV}) {
    const Eigen::Matrix<double, 3, kN> rows = J * P_.middleRows<3>(first);
    P_.middleRows<3>(first) = rows;
    const Eigen::Matrix<double, kN, 3> cols = P_.middleCols<3>(first) * J;
    P_.middleCols<3>(first) = cols;
  }
  state::symmetrize(P_);
  ++generation_;
}

void RangeTrack::activate_slot(int slot, double value, double sigma) {
  const int i = kB + slot;
  x_(i) = value;
  P_.row(i).setZero();
  P_.col(i).setZero();
  P_(i, i) = sigma * sigma;
  ++generation_;
}

}  // namespace uwbfuse::fusion::filter
