#pragma once
// The UWB/IMU error-state EKF (state/imu_state.h): the IMU's mechanisation predicts, raw ranges
// (update/updater_range.h), zero-velocity and known-height updates correct. Started from the
// range-only track (position, velocity, range offsets and their covariance), so it can start
// while the tag moves. Its covariance takes one step per `covariance_interval` of samples (and
// before every update) rather than one per sample: the nominal state follows every sample.
#include "fusion/filter/range_track.h"
#include "fusion/state/state_helper.h"
#include "fusion/update/updater_range.h"
#include "fusion/update/updater_zero_velocity.h"

namespace uwbfuse::fusion::filter {

struct ImuFilterConfig {
  state::ImuNoiseDensities noise = state::generic_mems_imu_noise();
  double gravity = 9.80665;  // m/s^2
  // m: the UWB antenna's position in the IMU's body frame (state/lever_arm.h).
  Vec3 lever_arm = Vec3::Zero();
  double max_dt = 0.1;                // s: a longer IMU gap is bridged in steps of at most this
  double covariance_interval = 0.02;  // s: the covariance's step (samples in between are averaged)
  // Priors at the start (the attitude's come from the engine, which knows how it found it).
  double init_sigma_accel_bias = 0.2;               // m/s^2: an uncalibrated MEMS part
  double init_sigma_gyro_bias = 1.0 * state::kDeg;  // rad/s
  // The IMU's time offset against the UWB clock: a state when on (stamps of separately clocked
  // devices routinely disagree by tens of ms), fixed at 0 when off.
  bool estimate_time_offset = true;
  double init_sigma_time_offset = 0.02;  // s
  state::ParameterWalks walks{1e-4, 1e-4, 1e-4};  // s/sqrt(s), m/sqrt(s), m/sqrt(s)
};

// How the engine found the attitude it starts a filter with.
struct AttitudePrior {
  state::Quat q = state::Quat::Identity();
  double sigma_tilt = 2.0 * state::kDeg;   // rad
  double sigma_yaw = 30.0 * state::kDeg;   // rad
  Vec3 gyro_bias = Vec3::Zero();           // rad/s
  double sigma_gyro_bias = -1.0;           // rad/s; < 0: the configuration's prior
};

class ImuFilter {
 public:
  // Starts at time t (IMU clock; the track's time is taken as that instant) from the track's
  // antenna position, velocity and range offsets with their covariance, and the attitude prior.
  void initialise(double t, const RangeTrack& track, int slots, const AttitudePrior& att, const ImuFilterConfig& c);
  bool initialised() const { return initialised_; }

  // Propagates to sample.t with the previous sample held, then keeps this one.
  void add_imu(const ImuSample& sample);
  // Propagates to t (>= state time) with the last sample held.
  void propagate_to(double t);

  update::RangeUpdateResult update_range(const update::RangeObservation& o, const update::RobustConfig& rc,
                                         const update::RangeUpdateOptions& opt);
  bool update_zero_velocity(const update::ZeroVelocityPolicy& policy, const update::StaticDetector& d);
  void update_height(double h, double sigma);
  // Position and velocity uncertainty reopened (m, m/s), correlations cut: see RangeTrack::reopen.
  void reopen(double sigma_position, double sigma_velocity);
  // Position and velocity made `factor` times as uncertain, correlations kept.
  void inflate(double factor);
  // Position and velocity replaced by their mirror images through a plane (unit normal n, point c).
  void reflect(const Vec3& n, const Vec3& c);
  void activate_slot(int slot, double value, double sigma);

  // The state with its covariance brought up to the state's time.
  const state::ImuState& state();
  const state::ImuState& state_unsettled() const { return s_; }  // P may lag the nominal state
  Vec3 antenna_position() const { return state::antenna_position(s_.x, cfg_.lever_arm); }
  Mat3 antenna_covariance();
  // The antenna at time t on the UWB clock (state/lever_arm.h): what a fix stamped t reports.
  Vec3 antenna_position_at(double t) const { return state::antenna_position_at(s_.x, cfg_.lever_arm, t); }
  Mat3 antenna_covariance_at(double t);
  const Vec3& lever_arm() const { return cfg_.lever_arm; }
  const ImuFilterConfig& config() const { return cfg_; }
  // Which filter this is (its owner numbers them at initialise; a copy is the same filter) and
  // how often its state jumped since (reopened, inflated, reflected, a slot activated): the
  // smoother links nodes only within one (id, jumps).
  void set_id(long id) { id_ = id; }
  long id() const { return id_; }
  int jumps() const { return jumps_; }

  // For the RTS smoother: with tracking on, every covariance step also composes its transition
  // into transition_since_mark() (= F_n ... F_1 since the last mark_transition()).
  using TransitionMatrix = state::ErrMat;
  void track_transition(bool on) {
    track_transition_ = on;
    transition_.setIdentity();
  }
  const TransitionMatrix& transition_since_mark() {
    settle();
    return transition_;
  }
  void mark_transition() { transition_.setIdentity(); }

 private:
  void step(const Vec3& acc, const Vec3& gyro, double dt);  // nominal now, covariance accumulated
  void settle();  // the accumulated covariance step, if any

  ImuFilterConfig cfg_;
  state::ImuState s_;
  int slots_ = 0;
  ImuSample last_;
  bool have_last_ = false;
  bool initialised_ = false;
  // The covariance step being accumulated: from state x0, over pending_dt, sums of f dt, w dt.
  state::Nominal pending_x0_;
  double pending_dt_ = 0.0;
  Vec3 pending_f_ = Vec3::Zero(), pending_w_ = Vec3::Zero();
  // While it holds one sample: that sample's specific force and attitude terms, which the
  // covariance step then reuses instead of forming them again from the means.
  int pending_samples_ = 0;
  Vec3 pending_acc_ = Vec3::Zero();
  state::StepAttitude pending_att_;
  bool track_transition_ = false;
  TransitionMatrix transition_ = TransitionMatrix::Identity();
  long id_ = 0;
  int jumps_ = 0;
};

}  // namespace uwbfuse::fusion::filter
