#pragma once
// Heading is unobservable until the tag accelerates: a bank of UWB/IMU filters, one per initial
// yaw (evenly spread), run side by side; each accumulates the range innovations' -2 log
// likelihood (NIS, capped so one outlier decides nothing, plus log S), and the best is the
// output. Once the heading is resolved the bank is pruned to its best filter: for
// `prune_epochs` consecutive range epochs with the same best filter, its yaw sigma is below
// prune_max_yaw_sigma and every other filter trails by prune_score_margin (10 is a likelihood
// ratio of about e^5 = 150) or has converged to the same attitude.
#include <array>

#include "fusion/engine/mirror_guard.h"
#include "fusion/filter/imu_filter.h"

namespace uwbfuse::fusion::engine {

struct HeadingBankConfig {
  int hypotheses = 8;                  // 1..kMaxHypotheses
  bool prune = true;
  int prune_epochs = 20;               // range epochs
  double prune_score_margin = 10.0;
  double prune_max_yaw_sigma_deg = 5.0;  // deg
  double prune_duplicate_deg = 2.0;      // deg
  double score_nis_cap = 30.0;
};

class HeadingBank {
 public:
  static constexpr int kMaxHypotheses = 16;

  // One filter per yaw k * 360 / n deg (about z, before the tilt of `att.q`, whose yaw is
  // replaced); sigma_yaw of each is att.sigma_yaw (the spacing's half-width covers the circle).
  // `geometry`: the anchors', for the mirror policy (each filter keeps the track's side).
  void initialise(double t, const filter::RangeTrack& track, int slots, const filter::AttitudePrior& att,
                  const filter::ImuFilterConfig& fc, const HeadingBankConfig& bc,
                  const multilateration::AnchorGeometry& geometry);
  void clear() { n_active_ = 0; }
  bool active() const { return n_active_ > 0; }
  int size() const { return n_active_; }
  bool resolved() const { return n_active_ == 1; }
  int generation() const { return generation_; }  // initialisations so far

  filter::ImuFilter& best() { return bank_[best_]; }
  const filter::ImuFilter& best() const { return bank_[best_]; }
  int best_index() const { return best_; }
  filter::ImuFilter& filter(int k) { return bank_[k]; }
  double score(int k) const { return score_[k]; }

  void add_imu(const ImuSample& s);
  void propagate_to(double t);
  // Updates every filter; returns the best filter's result (the output's).
  update::RangeUpdateResult update_range(const update::RangeObservation& o, const update::RobustConfig& rc,
                                         const update::RangeUpdateOptions& opt);
  // After an epoch's ranges: picks the best, prunes once resolved. `selected` (out): the
  // best filter's index before pruning moved it to slot 0 (its index during this epoch).
  void end_epoch(int& selected);
  // The mirror policy (mirror_guard.h) for every filter; returns how many were reflected.
  int keep_sides(double t);
  MirrorGuard& guard(int k) { return guard_[k]; }

 private:
  HeadingBankConfig cfg_;
  std::array<filter::ImuFilter, kMaxHypotheses> bank_;
  std::array<double, kMaxHypotheses> score_{};
  std::array<MirrorGuard, kMaxHypotheses> guard_{};
  int n_active_ = 0;
  int best_ = 0;
  int resolved_epochs_ = 0;
  int generation_ = 0;
};

}  // namespace uwbfuse::fusion::engine
