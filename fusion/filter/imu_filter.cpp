#include "fusion/filter/imu_filter.h"

#include <algorithm>

#include "fusion/update/updater_height.h"

namespace uwbfuse::fusion::filter {

using namespace state;

void ImuFilter::initialise(double t, const RangeTrack& track, int slots, const AttitudePrior& att,
                           const ImuFilterConfig& c) {
  cfg_ = c;
  slots_ = std::clamp(slots, 0, kMaxAnchors);
  if (!cfg_.estimate_time_offset) cfg_.walks.td = 0.0;
  s_ = ImuState{};
  s_.x.t = t;
  s_.x.q = att.q;
  s_.x.bg = att.gyro_bias;
  const RangeTrack::VecN& tx = track.state_vector();
  const RangeTrack::MatN& tP = track.covariance();
  // Antenna -> IMU: p = p_antenna - R l, so dp = dp_antenna + R [l]x dth (lever_arm.h).
  s_.x.p = tx.segment<3>(RangeTrack::kP) - att.q * cfg_.lever_arm;
  s_.x.v = tx.segment<3>(RangeTrack::kV);
  s_.x.c = tx(RangeTrack::kC);
  s_.x.b = tx.segment<kMaxAnchors>(RangeTrack::kB);
  // The track's [p v c b] and their covariance map one to one onto the same states here.
  constexpr int kTrackToImu[RangeTrack::kN] = {kP, kP + 1, kP + 2, kV, kV + 1, kV + 2, kC,
                                               kB, kB + 1, kB + 2, kB + 3, kB + 4, kB + 5, kB + 6, kB + 7};
  ErrMat P = ErrMat::Zero();
  for (int i = 0; i < RangeTrack::kN; ++i)
    for (int j = 0; j < RangeTrack::kN; ++j) P(kTrackToImu[i], kTrackToImu[j]) = tP(i, j);
  P.block<3, 3>(kTh, kTh).diagonal() << att.sigma_tilt * att.sigma_tilt, att.sigma_tilt * att.sigma_tilt,
      att.sigma_yaw * att.sigma_yaw;
  const double sbg = att.sigma_gyro_bias >= 0.0 ? att.sigma_gyro_bias : cfg_.init_sigma_gyro_bias;
  P.block<3, 3>(kBa, kBa).diagonal().setConstant(cfg_.init_sigma_accel_bias * cfg_.init_sigma_accel_bias);
  P.block<3, 3>(kBg, kBg).diagonal().setConstant(sbg * sbg);
  P(kTd, kTd) = cfg_.estimate_time_offset ? cfg_.init_sigma_time_offset * cfg_.init_sigma_time_offset : 0.0;
  if (!cfg_.lever_arm.isZero()) {
    ErrMat T = ErrMat::Identity();
    T.block<3, 3>(kP, kTh) = att.q.toRotationMatrix() * skew(cfg_.lever_arm);
    P = T * P * T.transpose();
  }
  StateHelper::initialise(s_, P);
  jumps_ = 0;
  pending_dt_ = 0.0;
  have_last_ = false;
  initialised_ = true;
  transition_.setIdentity();
}

void ImuFilter::step(const Vec3& acc, const Vec3& gyro, double dt) {
  const state::StepAttitude att = state::step_attitude(s_.x, gyro, dt);
  if (pending_dt_ == 0.0) {
    pending_x0_ = s_.x;
    pending_f_.setZero();
    pending_w_.setZero();
    pending_samples_ = 0;
    pending_acc_ = acc;
    pending_att_ = att;
  }
  ++pending_samples_;
  propagate_nominal(s_.x, att, acc, dt, cfg_.gravity);
  pending_dt_ += dt;
  pending_f_ += acc * dt;
  pending_w_ += gyro * dt;
  if (pending_dt_ >= cfg_.covariance_interval) settle();
}

void ImuFilter::settle() {
  if (pending_dt_ <= 0.0) return;
  const Vec3 f = pending_f_ / pending_dt_, w = pending_w_ / pending_dt_;
  if (track_transition_) transition_ = transition_matrix(pending_x0_, f, w, pending_dt_) * transition_;
  if (pending_samples_ == 1)
    StateHelper::propagate(s_, pending_x0_, pending_att_, pending_acc_, pending_dt_, cfg_.noise, cfg_.walks, slots_);
  else
    StateHelper::propagate(s_, pending_x0_, f, w, pending_dt_, cfg_.noise, cfg_.walks, slots_);
  pending_dt_ = 0.0;
}

void ImuFilter::propagate_to(double t) {
  if (!initialised_ || !have_last_) {
    s_.x.t = std::max(s_.x.t, t);
    return;
  }
  while (t > s_.x.t) {
    const double dt = std::min(t - s_.x.t, cfg_.max_dt);
    step(last_.acc, last_.gyro, dt);
    if (t - s_.x.t < 1e-12) s_.x.t = t;
  }
}

void ImuFilter::add_imu(const ImuSample& sample) {
  if (initialised_ && sample.t > s_.x.t) propagate_to(sample.t);
  last_ = sample;
  have_last_ = true;
}

const ImuState& ImuFilter::state() {
  settle();
  return s_;
}

Mat3 ImuFilter::antenna_covariance() {
  settle();
  return state::antenna_covariance(s_, cfg_.lever_arm);
}

Mat3 ImuFilter::antenna_covariance_at(double t) {
  settle();
  return state::antenna_covariance_at(s_, cfg_.lever_arm, t);
}

update::RangeUpdateResult ImuFilter::update_range(const update::RangeObservation& o, const update::RobustConfig& rc,
                                                  const update::RangeUpdateOptions& opt) {
  settle();
  const Nominal x0 = s_.x;
  auto model = [&](const ErrVec& dx, double& h, Eigen::Matrix<double, 1, kDim>& H) {
    update::imu_range_model(x0, cfg_.lever_arm, o, dx, h, H);
  };
  return StateHelper::update_range(s_, o.d, o.sigma, rc, opt, model);
}

bool ImuFilter::update_zero_velocity(const update::ZeroVelocityPolicy& policy, const update::StaticDetector& d) {
  settle();
  return policy.apply(s_, d, cfg_.gravity);
}

void ImuFilter::update_height(double h, double sigma) {
  settle();
  update::update_height(s_, h, sigma, cfg_.lever_arm);
}

void ImuFilter::reopen(double sigma_position, double sigma_velocity) {
  settle();
  const double sp[3] = {sigma_position, sigma_position, std::max(sigma_position, std::sqrt(s_.P(kP + 2, kP + 2)))};
  const double sv[3] = {sigma_velocity, sigma_velocity, sigma_velocity};
  StateHelper::reopen(s_, kP, 3, sp);
  StateHelper::reopen(s_, kV, 3, sv);
  ++jumps_;
}

void ImuFilter::inflate(double factor) {
  settle();
  StateHelper::inflate(s_, kP, 6, factor);
  ++jumps_;
}

void ImuFilter::reflect(const Vec3& n, const Vec3& c) {
  settle();
  StateHelper::reflect(s_, n, c);
  ++jumps_;
}

void ImuFilter::activate_slot(int slot, double value, double sigma) {
  settle();
  slots_ = std::max(slots_, slot + 1);
  StateHelper::activate_slot(s_, slot, value, sigma);
  ++jumps_;
}

}  // namespace uwbfuse::fusion::filter
