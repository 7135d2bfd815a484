#pragma once
// The UWB/IMU error-state EKF: IMU mechanisation predicts; UWB position (loose, the paper's) or
// raw ranges (tight) correct; a height pseudo-measurement pins z; ZUPT and zero-rate updates
// while static. Position updates are NIS-gated; after `max_consecutive_rejections` rejections in
// a row the filter trusts UWB again (position reset to the fix, velocity uncertainty reopened),
// so a wrong prediction cannot lock the filter out and the covariance never runs away.
// The 16th error state is the tag's common range offset c (uncalibrated tag antenna delay): the
// tight update observes it, because three ranges in 2D over-determine the position. Every
// function that meets a UWB *fix* takes g, the fix's shift per metre of c
// (fix_offset_sensitivity in range_offset.h), since a fix of offset ranges sits at p + g c.
#include "fusion/ekf/imu_noise.h"
#include "fusion/ekf/lever_arm.h"
#include "fusion/ekf/range_offset.h"
#include "fusion/ekf/state.h"
#include "fusion/ekf/update/kalman_update.h"

namespace uwbfuse::fusion::ekf {

struct ImuEkfConfig {
  ImuNoiseDensities noise = paper_imu_noise();
  double noise_inflation = 1.5;   // multiplies the densities: covers scale/misalignment residuals
  double gravity = 9.80665;       // m/s^2
  // m: the UWB antenna's position in the IMU's body frame (lever_arm.h). Every UWB input (fix,
  // range, tag height) is of the antenna; the state's p is the IMU's.
  Vec3 lever_arm = Vec3::Zero();
  double max_dt = 0.1;            // s: a longer IMU gap is bridged in steps of at most this
  // Initial standard deviations.
  double init_sigma_velocity = 0.02;      // m/s (initialised while static)
  double init_sigma_tilt = 2.0 * kDeg;    // rad
  double init_sigma_yaw = 30.0 * kDeg;    // rad (one heading hypothesis covers +-22.5 deg)
  double init_sigma_accel_bias = 0.05;    // m/s^2
  double init_sigma_gyro_bias = 0.5 * kDeg;  // rad/s
  // The tag's common range offset c (m). Off: c stays 0 with zero variance (the updates then
  // are exactly the 15-state filter's). Prior sigma covers an uncalibrated DW1000 tag (5-30 cm
  // are common; 1 antenna-delay tick is 4.69 mm); its random walk covers temperature drift of
  // the delay (1e-4 m/sqrt(s): ~1 mm in two minutes).
  bool estimate_range_offset = true;
  double init_sigma_range_offset = 0.15;  // m
  double range_offset_rw = 1e-4;          // m/sqrt(s)
  // Per-anchor range biases b_k (m): a range to anchor k reads |p + R l - a_k| + c + b_k (an
  // anchor's own antenna-delay residual, or a fixed multipath share). anchor_biases: how many
  // anchors (0 .. anchor_biases-1, at most kMaxAnchors) get a state; 0 = off, the default (the
  // filter is then exactly the 16-state one). Only the tight update sees them. Prior sigma: the
  // residual an anchor calibration leaves (~1 cm); small on purpose, since only c + b_k is
  // observable from ranges (updater_range.h). Random walk as c's.
  int anchor_biases = 0;
  double init_sigma_anchor_bias = 0.01;  // m
  double anchor_bias_rw = 1e-4;          // m/sqrt(s)
  // Updates.
  double position_gate = kChi2_999[2];    // NIS threshold for the 2D position update
  double range_gate = kChi2_999[1];       // NIS threshold for one range (tight)
  // m: white noise of one raw range, the R of the tight update (the common offset is a state,
  // so R is only the noise; a static DW1000 range scatters by 2-5 cm).
  double range_sigma = 0.03;
  int max_consecutive_rejections = 10;    // then reset position to the UWB fix
  // Rejected epochs in which all ranges but one passed their gate: one NLOS anchor explains
  // them as well as a wrong state does (with three anchors a fix made of one outlier is as
  // self-consistent as a true one), so the filter waits longer (5 s at 10 Hz) before the reset.
  int max_outvoted_rejections = 50;
  double height_sigma = 0.005;            // m
  double zupt_sigma = 0.005;              // m/s
  double zero_rate_sigma = 1e-3;          // rad/s
  double reset_sigma_velocity = 0.2;      // m/s after a recovery reset
};

class ImuEkf {
 public:
  ImuEkf() = default;

  // p, p_cov: a UWB position of the antenna (fix or filtered fixes) of offset ranges, so the
  // IMU is at p - g c - R l: the prior correlates p with c through g and with the attitude
  // through the lever arm (both zero: p taken as is).
  void initialise(double t, const Vec3& p, const Mat3& p_cov, const Quat& q, const Vec3& gyro_bias,
                  const ImuEkfConfig& config, const Vec3& g = Vec3::Zero());
  bool initialised() const { return initialised_; }

  // Propagates to sample.t with the previous sample held, then keeps this one.
  void add_imu(const ImuSample& sample);
  // Propagates to t (>= state time) with the last sample held.
  void propagate_to(double t);

  // Loose update with a UWB-only fix (x, y; covariance m^2). Applies the recovery policy.
  UpdateResult update_position_xy(const Vec3& p, const Mat3& cov);
  // The same with the range offset a state: the fix predicted by `model` (made at this
  // filter's p and c); a model that failed falls back to the update above.
  UpdateResult update_fix_xy(const Vec3& p, const Mat3& cov, const FixModel& model);
  // Loose update with a full 3D fix (non-coplanar anchors).
  UpdateResult update_position_3d(const Vec3& p, const Mat3& cov);
  UpdateResult update_range(const Vec3& anchor, double d, double sigma);
  // The same for anchor number `index` (into the engine's anchor list): with per-anchor biases
  // on, its b_k is part of the model (other indices: the update above).
  UpdateResult update_range(const Vec3& anchor, int index, double d, double sigma);
  // NIS of a UWB fix (x, y) against the fix the state predicts (p + g c), without updating.
  double fix_nis(const Vec3& p, const Mat3& cov, const Vec3& g = Vec3::Zero()) const;
  // Recovery bookkeeping for callers that gate several updates per epoch (tight mode): one
  // verdict per epoch; `fix` is where to reset to if the rejections run on. `outvoted`: the
  // epoch was rejected but all its ranges except one passed their gate.
  void count_epoch(bool accepted, bool outvoted, const Vec3& fix, const Mat3& fix_cov,
                   const Vec3& g = Vec3::Zero());
  // Believe UWB: position to the fix less the offset's share and the lever arm (fix - g c - R l),
  // velocity uncertainty reopened, their correlations cut (except p's with c and the attitude,
  // which the fix implies).
  void reset_position(const Vec3& fix, const Mat3& fix_cov, const Vec3& g = Vec3::Zero());
  void update_height(double h);
  // Zero-velocity (+ zero-rate if gyro_quiet) update. With `gated`, v = 0 must pass the NIS test.
  UpdateResult update_static(const Vec3& mean_gyro, bool gyro_quiet, bool gated);

  const State& state() const { return s_; }
  // The per-anchor range biases (n = 0 when off): b (m), cov(b) = P (m^2).
  const AnchorBiases& anchor_biases() const { return s_.bias; }
  // Where the UWB antenna is (m) and its covariance (m^2): what a fused fix reports.
  Vec3 antenna_position() const { return ekf::antenna_position(s_.x, cfg_.lever_arm); }
  Mat3 antenna_covariance() const { return ekf::antenna_covariance(s_, cfg_.lever_arm); }
  const Vec3& lever_arm() const { return cfg_.lever_arm; }
  State& mutable_state() { return s_; }
  int consecutive_rejections() const { return rejections_; }
  int resets() const { return resets_; }
  long gated_ranges() const { return gated_ranges_; }  // ranges the range gate rejected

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
  double range_offset_rw_ = 0.0;  // m/sqrt(s), 0 unless the offset is estimated
  State s_;
  ImuSample last_;
  bool have_last_ = false;
  bool initialised_ = false;
  int rejections_ = 0;  // consecutive rejected epochs
  int unexplained_ = 0;  // of those, the ones not outvoted
  int resets_ = 0;
  // p's dependence on the error state when it is set from a UWB position (initialise, reset):
  // p = fix - R l - g c makes dp = R[l]x dth - g dc. Zero columns elsewhere.
  Eigen::Matrix<double, 3, kErr> position_from_fix_jacobian(const Vec3& g) const;
  bool track_transition_ = false;
  TransitionMatrix transition_ = TransitionMatrix::Identity();
  long gated_ranges_ = 0;
};

}  // namespace uwbfuse::fusion::ekf
