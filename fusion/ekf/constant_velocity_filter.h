#pragma once
// Range-only fallback (no IMU, or use_imu = false): a constant-velocity Kalman filter on the
// UWB-only fixes, state [p v] (m, m/s), white-acceleration process noise. Same gate and recovery
// policy as the IMU filter, and the same height constraint.
#include <Eigen/Core>

#include "fusion/ekf/update/kalman_update.h"
#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::ekf {

struct ConstantVelocityConfig {
  double accel_psd = 0.02;           // m^2/s^3, spectral density of the unmodelled acceleration
  double init_sigma_velocity = 0.2;  // m/s
  double position_gate = kChi2_999[2];
  int max_consecutive_rejections = 5;
  double height_sigma = 0.005;       // m
};

class ConstantVelocityFilter {
 public:
  static constexpr int kDim = 6;  // [p v]
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  using Mat6 = Eigen::Matrix<double, 6, 6>;

  void initialise(double t, const Vec3& p, const Mat3& p_cov, const ConstantVelocityConfig& c);
  bool initialised() const { return initialised_; }
  void predict(double t);
  UpdateResult update_position_xy(const Vec3& p, const Mat3& cov);
  void update_height(double h);

  Vec3 position() const { return x_.head<3>(); }
  Vec3 velocity() const { return x_.tail<3>(); }
  Mat3 position_cov() const { return P_.topLeftCorner<3, 3>(); }
  double time() const { return t_; }
  int resets() const { return resets_; }

  // For the RTS smoother (fusion/smoother): the full state, and the last predict()'s result
  // (before any update since) and its transition matrix (identity if time did not advance).
  const Vec6& state_vector() const { return x_; }
  const Mat6& covariance() const { return P_; }
  const Vec6& predicted_state_vector() const { return x_pred_; }
  const Mat6& predicted_covariance() const { return P_pred_; }
  const Mat6& last_transition() const { return F_last_; }

 private:
  template <int M>
  UpdateResult update(const Eigen::Matrix<double, M, 1>& r, const Eigen::Matrix<double, M, 6>& H,
                      const Eigen::Matrix<double, M, M>& R, double gate);

  ConstantVelocityConfig cfg_;
  Vec6 x_ = Vec6::Zero();
  Mat6 P_ = Mat6::Identity();
  double t_ = 0.0;
  Vec6 x_pred_ = Vec6::Zero();
  Mat6 P_pred_ = Mat6::Identity();
  Mat6 F_last_ = Mat6::Identity();
  bool initialised_ = false;
  int rejections_ = 0;
  int resets_ = 0;
};

}  // namespace uwbfuse::fusion::ekf
