#pragma once
// Anchor-to-anchor two-way ranges (`anchor_range` lines, for a future anchor self-survey): every
// pair in line of sight and within reach, each at `rate_hz`, the pairs in turn. Anchors do not
// move, so d = |a_i - a_j| + common bias + white noise (+ an occasional NLOS excess, a forklift or
// a person passing). The common bias is the anchors' shared antenna-delay error (they are usually
// all left at the same default). Parameters, units, defaults: docs/simulator.md.
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "fusion/sim/random.h"
#include "fusion/sim/site_event.h"

namespace uwbfuse::fusion::sim {

struct AnchorRangeConfig {
  bool enabled = true;
  double rate_hz = 1.0;           // Hz per pair
  double first_slot_s = 0.25;     // s
  double sigma_m = 0.03;          // m, white noise
  double common_bias_m = 0.03;    // m, on every pair
  double nlos_probability = 0.03;
  double nlos_mean_m = 0.25;      // m, excess ~ Exp(mean)
  double dropout_probability = 0.02;
  double max_range_m = 30.0;      // m: pairs further apart are not ranged
  double resolution_m = 0.001;    // m (0: not rounded)
};

void make_ideal(AnchorRangeConfig& c);  // no noise, NLOS, dropouts or rounding; the bias stays

class AnchorRangeModel {
 public:
  // pairs: (i, j) with i < j, in line of sight (site.h decides which).
  AnchorRangeModel(const AnchorRangeConfig& config, std::vector<Vec3> anchors,
                   std::vector<std::pair<int, int>> pairs, double t_end, double time_resolution,
                   std::uint64_t seed);

  bool done() const { return !ready_; }
  double next_t() const { return ready_->first; }
  void take(SiteEvent& ev);  // Kind::AnchorRange
  const std::vector<std::pair<int, int>>& pairs() const { return pairs_; }

 private:
  void advance();

  AnchorRangeConfig cfg_;
  std::vector<Vec3> anchors_;
  std::vector<std::pair<int, int>> pairs_;
  double t_end_, res_;
  Rng rng_;
  std::uint64_t slot_ = 0;
  std::optional<std::pair<double, InterAnchor>> ready_;
};

}  // namespace uwbfuse::fusion::sim
