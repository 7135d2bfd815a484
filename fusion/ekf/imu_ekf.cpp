#include "fusion/ekf/imu_ekf.h"

#include <Eigen/Cholesky>

#include "fusion/ekf/propagator.h"
#include "fusion/ekf/update/updater_height.h"
#include "fusion/ekf/update/updater_position.h"
#include "fusion/ekf/update/updater_range.h"
#include "fusion/ekf/update/updater_zero_velocity.h"

namespace uwbfuse::fusion::ekf {

void ImuEkf::initialise(double t, const Vec3& p, const Mat3& p_cov, const Quat& q,
                        const Vec3& gyro_bias, const ImuEkfConfig& config, const Vec3& g) {
  cfg_ = config;
  noise_ = config.noise;
  noise_.gyro_white *= cfg_.noise_inflation;
  noise_.accel_white *= cfg_.noise_inflation;
  noise_.gyro_bias_rw *= cfg_.noise_inflation;
  noise_.accel_bias_rw *= cfg_.noise_inflation;
  s_ = State{};
  s_.x.t = t;
  s_.x.p = p;
  s_.x.q = q;
  s_.x.bg = gyro_bias;
  s_.P.setZero();
  s_.P.block<3, 3>(kP, kP) = p_cov;
  s_.P.block<3, 3>(kV, kV).diagonal().setConstant(cfg_.init_sigma_velocity * cfg_.init_sigma_velocity);
  // Tilt and yaw errors are world-frame ideas; with a near-level start the body-frame error's
  // x, y are tilt and z is heading.
  s_.P.block<3, 3>(kTh, kTh).diagonal() << cfg_.init_sigma_tilt * cfg_.init_sigma_tilt,
      cfg_.init_sigma_tilt * cfg_.init_sigma_tilt, cfg_.init_sigma_yaw * cfg_.init_sigma_yaw;
  s_.P.block<3, 3>(kBa, kBa).diagonal().setConstant(cfg_.init_sigma_accel_bias * cfg_.init_sigma_accel_bias);
  s_.P.block<3, 3>(kBg, kBg).diagonal().setConstant(cfg_.init_sigma_gyro_bias * cfg_.init_sigma_gyro_bias);
  range_offset_rw_ = 0.0;
  if (cfg_.estimate_range_offset) {
    // c ~ N(0, s^2) and p_true = p - g c: cov(p) grows by g g^T s^2, cov(p, c) = -g s^2.
    const double var_c = cfg_.init_sigma_range_offset * cfg_.init_sigma_range_offset;
    s_.P(kC, kC) = var_c;
    s_.P.block<3, 3>(kP, kP) += g * g.transpose() * var_c;
    s_.P.block<3, 1>(kP, kC) = -g * var_c;
    s_.P.block<1, 3>(kC, kP) = -g.transpose() * var_c;
    range_offset_rw_ = cfg_.range_offset_rw;
  }
  initialised_ = true;
  rejections_ = unexplained_ = 0;
  transition_.setIdentity();
}

void ImuEkf::propagate_to(double t) {
  if (!initialised_ || !have_last_) {
    s_.x.t = std::max(s_.x.t, t);
    return;
  }
  while (t > s_.x.t) {
    const double dt = std::min(t - s_.x.t, cfg_.max_dt);
    if (track_transition_) transition_ = transition_matrix(s_.x, last_.acc, last_.gyro, dt) * transition_;
    propagate(s_, last_.acc, last_.gyro, dt, cfg_.gravity, noise_, range_offset_rw_);
    if (t - s_.x.t < 1e-12) s_.x.t = t;
  }
}

void ImuEkf::add_imu(const ImuSample& sample) {
  if (initialised_ && sample.t > s_.x.t) propagate_to(sample.t);
  last_ = sample;
  have_last_ = true;
}

UpdateResult ImuEkf::update_position_xy(const Vec3& p, const Mat3& cov) {
  const UpdateResult r = ekf::update_position_xy(s_, p.head<2>(), cov.topLeftCorner<2, 2>(),
                                                 cfg_.position_gate);
  count_epoch(r.accepted, false, p, cov);
  return r;
}

UpdateResult ImuEkf::update_fix_xy(const Vec3& p, const Mat3& cov, const FixModel& m) {
  if (!m.ok) return update_position_xy(p, cov);
  // The shift the offset puts on a fix here, taken as the reset's g (secant, not tangent).
  Vec3 shift = Vec3::Zero();
  shift.head<2>() = m.h - s_.x.p.head<2>();
  const Vec3 g = std::abs(s_.x.c) > 1e-6 ? Vec3(shift / s_.x.c) : Vec3(m.dc.x(), m.dc.y(), 0.0);
  const UpdateResult r = ekf::update_fix_xy(s_, p.head<2>(), cov.topLeftCorner<2, 2>(),
                                            cfg_.position_gate, m.h, m.dp, m.dc);
  count_epoch(r.accepted, false, p, cov, g);
  return r;
}

double ImuEkf::fix_nis(const Vec3& p, const Mat3& cov, const Vec3& g) const {
  // Predicted fix p + g c: H = [I2 0 ... g_xy] over (p_xy, c).
  const Eigen::Vector2d gxy = g.head<2>();
  const Eigen::Vector2d r = p.head<2>() - s_.x.p.head<2>() - gxy * s_.x.c;
  const Eigen::Vector2d Ppc = s_.P.block<2, 1>(kP, kC);
  const Eigen::Matrix2d S = s_.P.block<2, 2>(kP, kP) + Ppc * gxy.transpose() +
                            gxy * Ppc.transpose() + gxy * gxy.transpose() * s_.P(kC, kC) +
                            cov.topLeftCorner<2, 2>();
  return r.dot(S.ldlt().solve(r));
}

void ImuEkf::count_epoch(bool accepted, bool outvoted, const Vec3& fix, const Mat3& fix_cov,
                         const Vec3& g) {
  if (accepted) {
    rejections_ = unexplained_ = 0;
    return;
  }
  ++rejections_;
  if (!outvoted) ++unexplained_;
  if (unexplained_ >= cfg_.max_consecutive_rejections || rejections_ >= cfg_.max_outvoted_rejections)
    reset_position(fix, fix_cov, g);
}

void ImuEkf::reset_position(const Vec3& fix, const Mat3& fix_cov, const Vec3& g) {
  const Eigen::Vector2d gxy = g.head<2>();
  const double var_c = s_.P(kC, kC);
  s_.x.p.head<2>() = fix.head<2>() - gxy * s_.x.c;
  s_.x.v.setZero();
  s_.P.block<3, kErr>(kP, 0).setZero();
  s_.P.block<kErr, 3>(0, kP).setZero();
  s_.P.block<3, kErr>(kV, 0).setZero();
  s_.P.block<kErr, 3>(0, kV).setZero();
  // p = fix - g c with the fix independent of the state: cov(p) = fix_cov + g g^T var_c,
  // cov(p, c) = -g var_c.
  s_.P.block<2, 2>(kP, kP) = fix_cov.topLeftCorner<2, 2>() + gxy * gxy.transpose() * var_c;
  s_.P.block<2, 1>(kP, kC) = -gxy * var_c;
  s_.P.block<1, 2>(kC, kP) = -gxy.transpose() * var_c;
  s_.P(kP + 2, kP + 2) = cfg_.height_sigma * cfg_.height_sigma;
  s_.P.block<3, 3>(kV, kV).diagonal().setConstant(cfg_.reset_sigma_velocity * cfg_.reset_sigma_velocity);
  rejections_ = unexplained_ = 0;
  ++resets_;
}

UpdateResult ImuEkf::update_position_3d(const Vec3& p, const Mat3& cov) {
  const UpdateResult r = ekf::update_position_3d(s_, p, cov, kChi2_999[3]);
  count_epoch(r.accepted, false, p, cov);
  return r;
}

UpdateResult ImuEkf::update_range(const Vec3& anchor, double d, double sigma) {
  const UpdateResult r = ekf::update_range(s_, anchor, d, sigma, cfg_.range_gate);
  if (!r.accepted) ++gated_ranges_;
  return r;
}

void ImuEkf::update_height(double h) { ekf::update_height(s_, h, cfg_.height_sigma); }

UpdateResult ImuEkf::update_static(const Vec3& mean_gyro, bool gyro_quiet, bool gated) {
  const UpdateResult r = update_zero_velocity(s_, cfg_.zupt_sigma, gated ? kChi2_999[3] : 0.0);
  if (r.accepted && gyro_quiet) update_zero_rate(s_, mean_gyro, cfg_.zero_rate_sigma);
  return r;
}

}  // namespace uwbfuse::fusion::ekf
