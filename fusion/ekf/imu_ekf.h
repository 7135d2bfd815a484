#pragma once
// The UWB/IMU error-state EKF: IMU mechanisation predicts; UWB position (loose, the paper's) or
// raw ranges (tight) correct; a height pseudo-measurement pins z; ZUPT and zero-rate updates
// while static. Position updates are NIS-gated; after `max_consecutive_rejections` rejections in
// a row the filter trusts UWB again (position reset to the fix, velocity uncertainty reopened),
// so a wrong prediction cannot lock the filter out and the covariance never runs away.
#include "fusion/ekf/imu_noise.h"
#include "fusion/ekf/state.h"
#include "fusion/ekf/update/kalman_update.h"

namespace uwbfuse::fusion::ekf {

struct ImuEkfConfig {
  ImuNoiseDensities noise = paper_imu_noise();
  double noise_inflation = 1.5;   // multiplies the densities: covers scale/misalignment residuals
  double gravity = 9.80665;       // m/s^2
  double max_dt = 0.1;            // s: a longer IMU gap is bridged in steps of at most this
  // Initial standard deviations.
  double init_sigma_velocity = 0.02;      // m/s (initialised while static)
  double init_sigma_tilt = 2.0 * kDeg;    // rad
  double init_sigma_yaw = 30.0 * kDeg;    // rad (one heading hypothesis covers +-22.5 deg)
  double init_sigma_accel_bias = 0.05;    // m/s^2
  double init_sigma_gyro_bias = 0.5 * kDeg;  // rad/s
  // Updates.
  double position_gate = kChi2_999[2];    // NIS threshold for the 2D position update
  double range_gate = kChi2_999[1];       // NIS threshold for one range (tight)
  int max_consecutive_rejections = 10;    // then reset position to the UWB fix
  double height_sigma = 0.005;            // m
  double zupt_sigma = 0.005;              // m/s
  double zero_rate_sigma = 1e-3;          // rad/s
  double reset_sigma_velocity = 0.2;      // m/s after a recovery reset
};

class ImuEkf {
 public:
  ImuEkf() = default;

  void initialise(double t, const Vec3& p, const Mat3& p_cov, const Quat& q, const Vec3& gyro_bias,
                  const ImuEkfConfig& config);
  bool initialised() const { return initialised_; }

  // Propagates to sample.t with the previous sample held, then keeps this one.
  void add_imu(const ImuSample& sample);
  // Propagates to t (>= state time) with the last sample held.
  void propagate_to(double t);

  // Loose update with a UWB-only fix (x, y; covariance m^2). Applies the recovery policy.
  UpdateResult update_position_xy(const Vec3& p, const Mat3& cov);
  // Loose update with a full 3D fix (non-coplanar anchors).
  UpdateResult update_position_3d(const Vec3& p, const Mat3& cov);
  UpdateResult update_range(const Vec3& anchor, double d, double sigma);
  // Recovery bookkeeping for callers that gate several updates per epoch (tight mode): one
  // verdict per epoch; `fix` is where to reset to if the rejections run on.
  // NIS of a UWB fix (x, y) against the current state, without updating.
  double fix_nis(const Vec3& p, const Mat3& cov) const;
  void count_epoch(bool accepted, const Vec3& fix, const Mat3& fix_cov);
  // Believe UWB: position to the fix, velocity uncertainty reopened, their correlations cut.
  void reset_position(const Vec3& fix, const Mat3& fix_cov);
  void update_height(double h);
  // Zero-velocity (+ zero-rate if gyro_quiet) update. With `gated`, v = 0 must pass the NIS test.
  UpdateResult update_static(const Vec3& mean_gyro, bool gyro_quiet, bool gated);

  const State& state() const { return s_; }
  State& mutable_state() { return s_; }
  int consecutive_rejections() const { return rejections_; }
  int resets() const { return resets_; }

  // For the RTS smoother (fusion/smoother): with tracking on, every propagation step also
  // composes its transition matrix F into transition_since_mark() (= F_n ... F_1 since the last
  // mark_transition()), so the smoother can store one node per epoch instead of one per sample.
  using TransitionMatrix = Eigen::Matrix<double, kErr, kErr>;
  void track_transition(bool on) {
    track_transition_ = on;
    transition_.setIdentity();
  }
  const TransitionMatrix& transition_since_mark() const { return transition_; }
  void mark_transition() { transition_.setIdentity(); }

 private:
  ImuEkfConfig cfg_;
  ImuNoiseDensities noise_;
  State s_;
  ImuSample last_;
  bool have_last_ = false;
  bool initialised_ = false;
  int rejections_ = 0;
  int resets_ = 0;
  bool track_transition_ = false;
  TransitionMatrix transition_ = TransitionMatrix::Identity();
};

}  // namespace uwbfuse::fusion::ekf
