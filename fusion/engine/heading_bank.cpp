#include "fusion/engine/heading_bank.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace uwbfuse::fusion::engine {

void HeadingBank::initialise(double t, const filter::RangeTrack& track, int slots, const filter::AttitudePrior& att,
                             const filter::ImuFilterConfig& fc, const HeadingBankConfig& bc,
                             const multilateration::AnchorGeometry& geometry) {
  cfg_ = bc;
  const int n = std::clamp(bc.hypotheses, 1, kMaxHypotheses);
  // The tilt of att.q without its yaw: R = Rz(yaw) * R_tilt.
  const Mat3 R = att.q.toRotationMatrix();
  const double yaw0 = std::atan2(R(1, 0), R(0, 0));
  const state::Quat tilt = (Eigen::AngleAxisd(-yaw0, Vec3::UnitZ()) * att.q).normalized();
  for (int k = 0; k < n; ++k) {
    filter::AttitudePrior a = att;
    const double yaw = n == 1 ? yaw0 : 2.0 * std::numbers::pi * k / n;
    a.q = (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * tilt).normalized();
    bank_[k].initialise(t, track, slots, a, fc);
    bank_[k].set_id(static_cast<long>(generation_ + 1) * kMaxHypotheses + k);
    guard_[k].start(geometry, track.position());
    score_[k] = 0.0;
  }
  n_active_ = n;
  best_ = 0;
  resolved_epochs_ = 0;
  ++generation_;
}

void HeadingBank::add_imu(const ImuSample& s) {
  for (int k = 0; k < n_active_; ++k) bank_[k].add_imu(s);
}

void HeadingBank::propagate_to(double t) {
  for (int k = 0; k < n_active_; ++k) bank_[k].propagate_to(t);
}

update::RangeUpdateResult HeadingBank::update_range(const update::RangeObservation& o, const update::RobustConfig& rc,
                                                    const update::RangeUpdateOptions& opt) {
  update::RangeUpdateResult out;
  for (int k = 0; k < n_active_; ++k) {
    const update::RangeUpdateResult r = bank_[k].update_range(o, rc, opt);
    score_[k] += std::min(r.nu * r.nu, cfg_.score_nis_cap) + r.log_det_s;
    if (k == best_) out = r;
  }
  return out;
}

void HeadingBank::end_epoch(int& selected) {
  selected = best_;
  if (n_active_ == 0) return;
  const int prev = best_;
  best_ = static_cast<int>(std::min_element(score_.begin(), score_.begin() + n_active_) - score_.begin());
  selected = best_;
  if (n_active_ == 1 || !cfg_.prune) return;
  constexpr double kDeg = std::numbers::pi / 180.0;
  const state::ImuState& b = bank_[best_].state();
  bool resolved = std::sqrt(b.P(state::kTh + 2, state::kTh + 2)) < cfg_.prune_max_yaw_sigma_deg * kDeg;
  for (int k = 0; resolved && k < n_active_; ++k)
    resolved = k == best_ || score_[k] - score_[best_] >= cfg_.prune_score_margin ||
               bank_[k].state_unsettled().x.q.angularDistance(b.x.q) < cfg_.prune_duplicate_deg * kDeg;
  resolved_epochs_ = resolved ? (best_ == prev ? resolved_epochs_ + 1 : 1) : 0;
  if (resolved_epochs_ < cfg_.prune_epochs) return;
  if (best_ != 0) {
    bank_[0] = bank_[best_];
    score_[0] = score_[best_];
    guard_[0] = guard_[best_];
  }
  best_ = 0;
  n_active_ = 1;
}

int HeadingBank::keep_sides(double t) {
  int reflected = 0;
  for (int k = 0; k < n_active_; ++k) {
    filter::ImuFilter& f = bank_[k];
    if (!guard_[k].active()) continue;
    const Vec3& n = guard_[k].geometry().normal;
    const state::ErrMat& P = f.state().P;
    const double var_s = n.dot(f.antenna_covariance() * n);
    const double var_vn = n.dot(P.block<3, 3>(state::kV, state::kV) * n);
    if (guard_[k].check(t, f.antenna_position(), f.state_unsettled().x.v, var_s, var_vn).reflect) {
      f.reflect(n, guard_[k].geometry().centroid);
      ++reflected;
    }
  }
  return reflected;
}

}  // namespace uwbfuse::fusion::engine
