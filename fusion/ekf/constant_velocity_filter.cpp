#include "fusion/ekf/constant_velocity_filter.h"

#include <Eigen/Cholesky>
#include <cmath>

namespace uwbfuse::fusion::ekf {

void ConstantVelocityFilter::initialise(double t, const Vec3& p, const Mat3& p_cov,
                                        const ConstantVelocityConfig& c) {
  cfg_ = c;
  t_ = t;
  x_.setZero();
  x_.head<3>() = p;
  P_.setZero();
  P_.topLeftCorner<3, 3>() = p_cov;
  P_(2, 2) = std::max(P_(2, 2), c.height_sigma * c.height_sigma);
  P_.bottomRightCorner<3, 3>().diagonal().setConstant(c.init_sigma_velocity * c.init_sigma_velocity);
  initialised_ = true;
  rejections_ = 0;
  accepts_ = 0;
}

void ConstantVelocityFilter::predict(double t) {
  const double dt = t - t_;
  if (!initialised_) return;
  if (!(dt > 0.0)) {  // no time passed: the prediction is the state itself (for the smoother)
    F_last_.setIdentity();
    x_pred_ = x_;
    P_pred_ = P_;
    return;
  }
  Mat6 F = Mat6::Identity();
  F.topRightCorner<3, 3>().diagonal().setConstant(dt);
  const double q = cfg_.accel_psd;
  Mat6 Q = Mat6::Zero();
  Q.topLeftCorner<3, 3>().diagonal().setConstant(q * dt * dt * dt / 3.0);
  Q.topRightCorner<3, 3>().diagonal().setConstant(q * dt * dt / 2.0);
  Q.bottomLeftCorner<3, 3>().diagonal().setConstant(q * dt * dt / 2.0);
  Q.bottomRightCorner<3, 3>().diagonal().setConstant(q * dt);
  x_ = F * x_;
  P_ = F * P_ * F.transpose() + Q;
  t_ = t;
  F_last_ = F;
  x_pred_ = x_;
  P_pred_ = P_;
}

UpdateResult ConstantVelocityFilter::update_position_xy(const Vec3& p, const Mat3& cov) {
  Eigen::Matrix<double, 2, 6> H = Eigen::Matrix<double, 2, 6>::Zero();
  H(0, 0) = 1.0;
  H(1, 1) = 1.0;
  const Eigen::Vector2d r = p.head<2>() - x_.head<2>();
  const Eigen::Matrix2d R = cov.topLeftCorner<2, 2>();
  const UpdateResult res = linear_kalman_update<6, 2>(x_, P_, r, H, R, cfg_.position_gate);
  if (res.accepted) {
    rejections_ = 0;
    ++accepts_;
  } else if (++rejections_ >= cfg_.max_consecutive_rejections) {
    const double z = x_(2);
    initialise(t_, Vec3(p.x(), p.y(), z), cov, cfg_);
    ++resets_;
  } else {
    accepts_ = 0;
  }
  return res;
}

void ConstantVelocityFilter::update_height(double h) {
  Eigen::Matrix<double, 1, 6> H = Eigen::Matrix<double, 1, 6>::Zero();
  H(0, 2) = 1.0;
  Eigen::Matrix<double, 1, 1> r, R;
  r << h - x_(2);
  R << cfg_.height_sigma * cfg_.height_sigma;
  linear_kalman_update<6, 1>(x_, P_, r, H, R, 0.0);
}

}  // namespace uwbfuse::fusion::ekf
