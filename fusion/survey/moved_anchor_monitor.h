#pragma once
// The moved-anchor alarm (docs/commissioning.md, "Moved-anchor alarm"): while the site runs, the
// anchors range each other (TREK1000 `ma`, recording `anchor_range` lines). Each pair's range
// minus its surveyed distance minus the anchors' common range bias should stay within the pair's
// noise; an anchor knocked or re-hung shows as the pairs touching it drifting together, each by
// the projection of the displacement on the pair's direction. A pair's robust (median) residual
// beyond `threshold_sigmas` for `hold_s` raises the alarm; the displacement that best explains all
// pairs' residuals names the anchor.
//
// Model, for anchor pair (i, j) with surveyed positions a_i, a_j:
//   d_ij = |a_i - a_j| + b + e_ij + noise,     r_ij = median over the window of (d_ij - |a_i - a_j|)
// b is the common bias (every anchor's shared antenna-delay error: it shifts every pair alike and
// is NOT a move), estimated as the median of the pairs' r_ij unless a survey supplies it. If
// anchor k moved by delta, e_kj = |a_k + delta - a_j| - |a_k - a_j| ~ u_kj . delta (u_kj the unit
// vector from j to k) and e_ij = 0 for the pairs not touching k.
//
// Pure math: the caller passes times (seconds on any one clock, non-decreasing within a second);
// nothing here reads a clock. Every buffer is sized when the monitor is made.
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::survey {

struct MovedAnchorConfig {
  // 1-sigma of one anchor-to-anchor range about its surveyed distance (the DW1000's noise), m.
  double sigma_m = 0.05;
  // The lowest sigma a pair's median is given, m: the surveyed distance's own error and the
  // anchors' individual antenna delays do not average away with more samples.
  double sigma_floor_m = 0.02;
  double threshold_sigmas = 3.0;
  double hold_s = 60.0;     // a pair drifting this long (s) raises the alarm
  double clear_s = 10.0;    // every pair back within the threshold this long (s) clears it
  double window_s = 20.0;   // each pair's median is over its samples of the last window_s (s)
  int max_samples_per_pair = 128;  // and at most this many (the newest)
  int min_samples = 5;      // a pair with fewer samples in its window is not judged
  double eval_interval_s = 1.0;    // pairs, bias and the fit are re-evaluated this often (s)
  // The fit's prior on a displacement, m: keeps directions the pairs do not see (the vertical of
  // coplanar anchors) at zero instead of at an arbitrary value.
  double displacement_prior_m = 1.0;
  // The vertical of a displacement is fitted only when the pairs determine it this well (1-sigma,
  // m); otherwise it is held at 0 (anchors at nearly one height see a vertical move only in the
  // second order).
  double vertical_sigma_max_m = 0.05;
};

// What a survey knows better than the configured default (by anchor id).
struct PairSigma {
  std::string a, b;
  double sigma_m = 0.05;
};
struct MovedAnchorPriors {
  double common_bias_m = std::numeric_limits<double>::quiet_NaN();  // NaN: estimated
  std::vector<PairSigma> pair_sigmas;
};

struct MonitoredAnchor {
  std::string id;
  Vec3 p = Vec3::Zero();  // m, the surveyed (configured) position
};

enum class AnchorRangeResult { Used, UnknownAnchor, SameAnchor, BadValue, OutOfOrder };

enum class MonitorState {
  NoData,    // no pair has enough samples in its window
  Ok,        // every judged pair within the threshold
  Drifting,  // some pair beyond it, for less than hold_s
  Alarm,     // some pair beyond it for hold_s; cleared after clear_s of every pair within it
};
const char* to_string(MonitorState s);

struct PairStatus {
  int i = 0, j = 0;          // anchor indices, i < j
  double surveyed_m = 0.0;   // |a_i - a_j|, m
  int samples = 0;           // in the window at the last evaluation
  double residual_m = std::numeric_limits<double>::quiet_NaN();  // median - bias, m; NaN: not judged
  double sigma_m = std::numeric_limits<double>::quiet_NaN();     // of that median (floored), m
  bool drifting = false;
  double drifting_for_s = 0.0;  // s, 0 when not drifting
};

struct MovedAnchorAlarm {
  bool active = false;
  int anchor = -1;            // index of the anchor most likely moved (-1: none fitted yet)
  Vec3 displacement_m = Vec3::Zero();  // its estimated displacement, m, in the anchors' frame
  double explained = 0.0;     // share (0..1) of the pairs' squared normalised residuals it removes
  bool ambiguous = false;     // another anchor explains the residuals almost as well (or < 4 anchors ranged)
  double raised_t = std::numeric_limits<double>::quiet_NaN();  // when raised, s
  std::vector<int> pairs;     // indices into status().pairs: the judged pairs touching `anchor`, largest |residual| first
};

struct MonitorCounters {
  std::uint64_t received = 0;
  std::uint64_t used = 0;
  std::uint64_t unknown_anchor = 0;
  std::uint64_t same_anchor = 0;
  std::uint64_t bad_value = 0;    // non-finite time or range, range <= 0 or over 10 km
  std::uint64_t out_of_order = 0; // more than 1 s older than the newest range
  std::uint64_t alarms_raised = 0;
};

struct MovedAnchorStatus {
  MonitorState state = MonitorState::NoData;
  double t = std::numeric_limits<double>::quiet_NaN();  // last evaluation, s
  double common_bias_m = std::numeric_limits<double>::quiet_NaN();
  bool bias_estimated = true;
  int judged_pairs = 0;
  std::vector<PairStatus> pairs;  // every pair i < j, in order (0,1), (0,2), ..., (1,2), ...
  MovedAnchorAlarm alarm;
  MonitorCounters counters;
  std::uint64_t evaluations = 0;  // changes whenever the status is re-evaluated
};

class MovedAnchorMonitor {
 public:
  MovedAnchorMonitor(std::vector<MonitoredAnchor> anchors, MovedAnchorConfig config = {},
                     MovedAnchorPriors priors = {});

  // One anchor-to-anchor range d (m) at time t (s). Re-evaluates at most every eval_interval_s.
  AnchorRangeResult add(double t, std::string_view from, std::string_view to, double d);
  AnchorRangeResult add(double t, int from, int to, double d);

  const MovedAnchorStatus& status() const { return status_; }
  const std::vector<MonitoredAnchor>& anchors() const { return anchors_; }
  const MovedAnchorConfig& config() const { return cfg_; }
  int pair_index(int i, int j) const;  // i != j, either order

 private:
  struct Hypothesis {
    int anchor = -1;
    Vec3 delta = Vec3::Zero();
    double bias = 0.0;
    double chi2 = 0.0;
  };
  void evaluate(double t);
  int anchor_index(std::string_view id) const;
  // Both use scratch_ (the evaluation's buffer).
  Hypothesis fit(int k);
  double bias_without(int k);

  std::vector<MonitoredAnchor> anchors_;
  MovedAnchorConfig cfg_;
  MovedAnchorPriors priors_;
  std::vector<double> pair_sigma_m_;     // per pair, one range's 1-sigma
  // Per pair, a ring of (t, d - surveyed) of max_samples_per_pair entries, flat.
  std::vector<double> ring_t_, ring_r_;
  std::vector<int> ring_head_, ring_count_;
  std::vector<double> drifting_since_;   // per pair, s; NaN when not drifting
  std::vector<char> watched_;            // per pair: drifting when the alarm last saw a drift
  std::vector<double> medians_, sigmas_, scratch_;  // evaluation buffers, sized once
  double newest_t_ = -std::numeric_limits<double>::infinity();
  double next_eval_t_ = -std::numeric_limits<double>::infinity();
  double clean_since_ = std::numeric_limits<double>::quiet_NaN();
  MovedAnchorStatus status_;
};

}  // namespace uwbfuse::fusion::survey
