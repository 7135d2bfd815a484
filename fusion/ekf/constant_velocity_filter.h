#pragma once
// Range-only fallback (no IMU, or use_imu = false): a constant-velocity Kalman filter on the
// UWB-only fixes, state [p v] (m, m/s), white-acceleration process noise. Same gate and recovery
// policy as the IMU filter, and the same height constraint. It seeds the IMU bank and the tight
// range-only filter (fusion/rangeonly/range_only_filter.h), whose settings live here too.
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
  // The tight (one range at a time) range-only output filter. A walking or slowly driven tag:
  // accelerations of ~1 m/s^2 over ~1 s, so q ~ 1 m^2/s^3 horizontally; a ground tag hardly
  // accelerates vertically.
  double range_accel_psd = 0.5;            // m^2/s^3, horizontal
  double range_vertical_accel_psd = 0.01;  // m^2/s^3
  double range_init_sigma_velocity = 1.0;  // m/s: the tag may already be moving at the start
  double range_gate = kChi2_999[1];        // chi-square, 1 dof, per range
  // m, one range's standard deviation in the tight filter: above TagConfig::range_sigma
  // because the range errors it sees are heavier-tailed than Gaussian (and position-dependent).
  double range_sigma = 0.15;
  int max_consecutive_range_rejections = 12;  // ~3 cycles of 4 ranges before the reopening
  // A state stuck where only some anchors agree (after a jump) accepts their ranges and rejects
  // the others': it is reopened too when half of the last `range_window` ranges were rejected.
  int range_window = 16;                   // ranges, at most 32
  double recovery_sigma_position = 0.5;    // m: covariance reopened to this (state kept)
  double recovery_sigma_velocity = 1.0;    // m/s
  // lost(): this many reopenings without a healthy window (<= 1/4 of its ranges rejected) between.
  int reopenings_before_lost = 2;
  // Per-anchor range offsets (antenna delay, RX-power bias), estimated as random walks: with
  // anchors clustered, a few cm between two anchors turn the bearing by d/baseline radians.
  bool estimate_anchor_offsets = true;
  double offset_init_sigma = 0.03;         // m: the spread of DW1000 antenna-delay calibrations
  double offset_psd = 1e-6;                // m^2/s, random-walk density of an offset
  // Coplanar anchors: +1 the tag is on the side the plane's normal points to (normal oriented
  // +z, else +x), -1 the other side, 0 the side of the first fixes.
  int plane_side = 0;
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
  // Fixes accepted in a row: a run of consistent fixes, not one that could be a mirror solution.
  int consecutive_accepts() const { return accepts_; }

  // For the RTS smoother (fusion/smoother): the full state, and the last predict()'s result
  // (before any update since) and its transition matrix (identity if time did not advance).
  const Vec6& state_vector() const { return x_; }
  const Mat6& covariance() const { return P_; }
  const Vec6& predicted_state_vector() const { return x_pred_; }
  const Mat6& predicted_covariance() const { return P_pred_; }
  const Mat6& last_transition() const { return F_last_; }

 private:
  ConstantVelocityConfig cfg_;
  Vec6 x_ = Vec6::Zero();
  Mat6 P_ = Mat6::Identity();
  double t_ = 0.0;
  Vec6 x_pred_ = Vec6::Zero();
  Mat6 P_pred_ = Mat6::Identity();
  Mat6 F_last_ = Mat6::Identity();
  bool initialised_ = false;
  int rejections_ = 0;
  int accepts_ = 0;
  int resets_ = 0;
};

}  // namespace uwbfuse::fusion::ekf
