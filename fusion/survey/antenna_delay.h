#pragma once
// Antenna-delay calibration from ranges over known distances, in the manner of Decawave APS014:
// a two-way range between devices i and j reads long by delta_i + delta_j, each device's delay
// error (its TX and RX antenna delays as configured against its real ones, seen once in a
// range). (a) Anchors: from their anchor-to-anchor ranges and a known layout (surveyed or
// configured): m_ij = |a_i - a_j| + delta_i + delta_j, a linear least squares over the pairs
// (Cauchy-weighted, so a pair behind a wall does not set two anchors' delays), determined when
// the pair graph has an odd cycle (three anchors ranging each other suffice). (b) A tag: set on
// a known point, its ranges to anchors with known delays give its own delay (their weighted
// median) and what remains per anchor (residual biases: multipath, orientation).
#include <optional>
#include <string>
#include <vector>

#include "fusion/survey/anchor_survey.h"

namespace uwbfuse::fusion::survey {

// One DW1000 time unit, 1 / (128 x 499.2 MHz) = 15.65 ps, as a distance: 4.69 mm.
constexpr double kDw1000TickSeconds = 1.0 / (128.0 * 499.2e6);
constexpr double kSpeedOfLight = 299792458.0;
constexpr double kDw1000TickMetres = kDw1000TickSeconds * kSpeedOfLight;
inline double delay_ticks(double delta_m) { return delta_m / kDw1000TickMetres; }

struct DelayEstimate {
  double delta_m = 0.0;   // m, the device's share of every range it takes part in
  double sigma_m = 0.0;   // m, 1-sigma
};

struct AnchorDelayResult {
  bool ok = false;
  std::string verdict;                  // when !ok
  std::vector<std::string> warnings;
  std::vector<DelayEstimate> anchor;    // per anchor (the input's order)
  std::vector<PairResult> pairs;        // fitted_m = |a_i - a_j| + delta_i + delta_j
  double rms_residual_m = 0.0;
};

// positions: the known layout (m), one per in.ids; in.height is not used.
AnchorDelayResult calibrate_anchor_delays(const SurveyInput& in, const std::vector<Vec3>& positions,
                                          const SurveyOptions& opt = {});

struct TagDelayResult {
  bool ok = false;
  std::string verdict;
  DelayEstimate tag;
  std::vector<double> residual_bias_m;  // per anchor, after the tag's and the anchor's delays
  std::vector<int> count;               // ranges used per anchor
};

// The tag at `point` (m); ranges[k]: its ranges to anchor k at positions[k], whose delay is
// anchor_delta_m[k] (0 for an anchor not calibrated).
TagDelayResult calibrate_tag_delay(const Vec3& point, const std::vector<Vec3>& positions,
                                   const std::vector<double>& anchor_delta_m,
                                   const std::vector<std::vector<double>>& ranges, const SurveyOptions& opt = {});

}  // namespace uwbfuse::fusion::survey
