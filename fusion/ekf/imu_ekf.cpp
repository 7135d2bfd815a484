#include "fusion/ekf/imu_ekf.h"

#include <Eigen/Cholesky>
#include <algorithm>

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
    s_.P(kC, kC) = cfg_.init_sigma_range_offset * cfg_.init_sigma_range_offset;
    range_offset_rw_ = cfg_.range_offset_rw;
  }
  // The IMU is at p - R l - g c: with c ~ N(0, var_c) and the attitude uncertain, p's
  // covariance grows by M P M^T and correlates with both (M: position_from_fix_jacobian).
  const Vec3 g_used = cfg_.estimate_range_offset ? g : Vec3::Zero();
  s_.x.p = p - s_.x.q * cfg_.lever_arm;
  const Eigen::Matrix<double, 3, kErr> M = position_from_fix_jacobian(g_used);
  const Eigen::Matrix<double, 3, kErr> MP = M * s_.P;  // P's p rows and columns are still p_cov only
  s_.P.block<3, 3>(kP, kP) += MP * M.transpose();
  for (int j = 0; j < kErr; ++j) {
    if (j >= kP && j < kP + 3) continue;
    s_.P.block<3, 1>(kP, j) = MP.col(j);
    s_.P.block<1, 3>(j, kP) = MP.col(j).transpose();
  }
  symmetrize(s_.P);
  // Per-anchor biases: b = 0 with the prior variance and no correlation. The start position is
  // made of biased ranges too, but at ~1 cm prior that correlation is left out (unlike c's).
  s_.bias.n = std::clamp(cfg_.anchor_biases, 0, kMaxAnchors);
  s_.bias.P.diagonal().head(s_.bias.n).setConstant(cfg_.init_sigma_anchor_bias * cfg_.init_sigma_anchor_bias);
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
    if (s_.bias.n > 0) propagate_anchor_biases(s_.bias, s_.x, last_.acc, last_.gyro, dt, cfg_.anchor_bias_rw);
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
                                                 cfg_.position_gate, cfg_.lever_arm);
  count_epoch(r.accepted, false, p, cov);
  return r;
}

UpdateResult ImuEkf::update_fix_xy(const Vec3& p, const Mat3& cov, const FixModel& m) {
  if (!m.ok) return update_position_xy(p, cov);
  // The shift the offset puts on a fix here, taken as the reset's g (secant, not tangent).
  Vec3 shift = Vec3::Zero();
  shift.head<2>() = m.h - antenna_position().head<2>();
  const Vec3 g = std::abs(s_.x.c) > 1e-6 ? Vec3(shift / s_.x.c) : Vec3(m.dc.x(), m.dc.y(), 0.0);
  const UpdateResult r = ekf::update_fix_xy(s_, p.head<2>(), cov.topLeftCorner<2, 2>(),
                                            cfg_.position_gate, m.h, m.dp, m.dc, cfg_.lever_arm);
  count_epoch(r.accepted, false, p, cov, g);
  return r;
}

double ImuEkf::fix_nis(const Vec3& p, const Mat3& cov, const Vec3& g) const {
  // Predicted fix: the antenna plus g c, H = [I2 0 -(R[l]x)_xy 0 0 g_xy].
  Eigen::Matrix<double, 2, kErr> H = antenna_jacobian(s_.x, cfg_.lever_arm).topRows<2>();
  H.col(kC) = g.head<2>();
  const Eigen::Vector2d r = p.head<2>() - antenna_position().head<2>() - g.head<2>() * s_.x.c;
  const Eigen::Matrix2d S = H * s_.P.lazyProduct(H.transpose()) + cov.topLeftCorner<2, 2>();
  return r.dot(S.ldlt().solve(r));
}

Eigen::Matrix<double, 3, kErr> ImuEkf::position_from_fix_jacobian(const Vec3& g) const {
  Eigen::Matrix<double, 3, kErr> M = Eigen::Matrix<double, 3, kErr>::Zero();
  M.block<3, 3>(0, kTh) = -antenna_attitude_jacobian(s_.x, cfg_.lever_arm);
  M.col(kC) = -g;
  return M;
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
  const Vec3 gxy(g.x(), g.y(), 0.0);
  s_.x.p.head<2>() = fix.head<2>() - (s_.x.q * cfg_.lever_arm).head<2>() - gxy.head<2>() * s_.x.c;
  s_.x.v.setZero();
  s_.P.block<3, kErr>(kP, 0).setZero();
  s_.P.block<kErr, 3>(0, kP).setZero();
  s_.P.block<3, kErr>(kV, 0).setZero();
  s_.P.block<kErr, 3>(0, kV).setZero();
  // p_xy = fix - (R l)_xy - g c with the fix independent of the state: cov(p_xy) = fix_cov +
  // M P M^T, cov(p_xy, y) = M P(:, y) (M's rows x, y; its p and v columns are zero).
  const Eigen::Matrix<double, 2, kErr> M = position_from_fix_jacobian(gxy).topRows<2>();
  const Eigen::Matrix<double, 2, kErr> MP = M * s_.P;
  s_.P.block<2, kErr>(kP, 0) = MP;
  s_.P.block<kErr, 2>(0, kP) = MP.transpose();
  s_.P.block<2, 2>(kP, kP) = fix_cov.topLeftCorner<2, 2>() + MP * M.transpose();
  s_.P(kP + 2, kP + 2) = cfg_.height_sigma * cfg_.height_sigma;
  s_.P.block<3, 3>(kV, kV).diagonal().setConstant(cfg_.reset_sigma_velocity * cfg_.reset_sigma_velocity);
  symmetrize(s_.P);
  if (s_.bias.n > 0) {
    // The same for the biases' cross block: p_xy's rows follow from the fix (M, evaluated on the
    // other states' rows, which this reset left alone), z and v are new and uncorrelated. The
    // b_k themselves are kept: they belong to the anchors, not to the lost track.
    s_.bias.cross.middleRows<3>(kV).setZero();
    s_.bias.cross.row(kP + 2).setZero();
    s_.bias.cross.middleRows<2>(kP) = M * s_.bias.cross;
  }
  rejections_ = unexplained_ = 0;
  ++resets_;
}

UpdateResult ImuEkf::update_position_3d(const Vec3& p, const Mat3& cov) {
  const UpdateResult r = ekf::update_position_3d(s_, p, cov, kChi2_999[3], cfg_.lever_arm);
  count_epoch(r.accepted, false, p, cov);
  return r;
}

UpdateResult ImuEkf::update_range(const Vec3& anchor, double d, double sigma) {
  const UpdateResult r = ekf::update_range(s_, anchor, d, sigma, cfg_.range_gate, cfg_.lever_arm);
  if (!r.accepted) ++gated_ranges_;
  return r;
}

UpdateResult ImuEkf::update_range(const Vec3& anchor, int index, double d, double sigma) {
  const UpdateResult r = ekf::update_range(s_, anchor, index, d, sigma, cfg_.range_gate, cfg_.lever_arm);
  if (!r.accepted) ++gated_ranges_;
  return r;
}

void ImuEkf::update_height(double h) { ekf::update_height(s_, h, cfg_.height_sigma, cfg_.lever_arm); }

UpdateResult ImuEkf::update_static(const Vec3& mean_gyro, bool gyro_quiet, bool gated) {
  const UpdateResult r = update_zero_velocity(s_, cfg_.zupt_sigma, gated ? kChi2_999[3] : 0.0);
  if (r.accepted && gyro_quiet) update_zero_rate(s_, mean_gyro, cfg_.zero_rate_sigma);
  return r;
}

}  // namespace uwbfuse::fusion::ekf
