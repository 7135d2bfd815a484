#pragma once
// What one tag's estimator is told: every setting of TagEngine, with its unit and default. The
// server keeps one per tag (defaults, then the configuration file's tags[] entries).
#include <limits>

#include "fusion/ekf/constant_velocity_filter.h"
#include "fusion/ekf/imu_ekf.h"
#include "fusion/ekf/static_detector.h"

namespace uwbfuse::fusion {

// Which side of the anchors' plane a track starts on, when the anchors are (nearly) coplanar.
enum class PlaneSide : unsigned char {
  Floor,  // the side the floor (TagConfig::floor_z) is on: ceiling anchors, a drone on its pad
  Below,  // below the plane (the side away from +z)
  Above,  // above it (anchors on tripods below a carried tag)
};

inline constexpr const char* to_string(PlaneSide s) {
  switch (s) {
    case PlaneSide::Floor: return "floor";
    case PlaneSide::Below: return "below";
    case PlaneSide::Above: return "above";
  }
  return "floor";
}

struct TagConfig {
  // Known tag height (m) for 2D solutions; NaN means "use the mean anchor height" (the paper's
  // coplanar set-up). Fusion modules may add fields; every field has a working default.
  double tag_height = std::numeric_limits<double>::quiet_NaN();
  // Coplanar anchors leave a tag's height known only up to its mirror through their plane: the
  // side a track starts on (docs/fusion.md, "Mirror policy"). Where a track starts, not a
  // constraint: continuity and the IMU carry the tag through the plane.
  PlaneSide anchor_plane_side = PlaneSide::Floor;
  double floor_z = 0.0;  // m, the floor's height in the anchors' frame (PlaneSide::Floor)
  bool use_imu = true;

  // m, one range's total error (LS/GN weights, fix covariance); the tight update's R is
  // ekf.range_sigma (white noise only: the common offset is estimated).
  double range_sigma = 0.10;
  // true: the EKF corrects with each raw range (gated one by one); false: with the UWB-only fix
  // (the paper's loose coupling). Tight is the default: it rejects a single NLOS range.
  bool tight_coupling = true;
  // Estimate the tag's common range offset (uncalibrated tag antenna delay) as a 16th EKF state,
  // so an uncalibrated tag just works. Tight coupling sees it in every epoch (one redundant
  // range); loose coupling (2D only) through the exact fix model h(p, c), and only once the drives
  // between stops have shown it (docs/fusion.md). false with loose coupling: the paper's scheme.
  bool estimate_range_offset = true;
  // Estimate a range bias b_k per anchor as well (ekf.anchor_biases, docs/fusion.md): for anchors
  // whose own antenna delays are not calibrated to the tag's c. Tight coupling only; off by
  // default (the prior ekf.init_sigma_anchor_bias, 1 cm, splits c + b_k: only the sum is seen).
  bool estimate_anchor_biases = false;
  int yaw_hypotheses = 8;        // heading is unobservable at start: one EKF per initial heading
  // Once the heading is resolved the bank is pruned to its best filter (steady state runs one).
  // Resolved: for `prune_epochs` consecutive range epochs with the same best filter, its heading
  // sigma is below prune_max_yaw_sigma_deg and every other filter either trails it by at least
  // prune_score_margin (the score is a -2 log likelihood, so 10 is a likelihood ratio of about
  // e^5 = 150) or has converged to the same attitude (within prune_duplicate_deg).
  bool prune_hypotheses = true;
  int prune_epochs = 20;                 // range epochs (2 s at 10 Hz)
  double prune_score_margin = 10.0;
  double prune_max_yaw_sigma_deg = 5.0;  // deg
  double prune_duplicate_deg = 2.0;      // deg
  double output_sigma = 0.03;    // m: first fused fix only once horizontal sigma is below this
  double imu_timeout = 0.5;      // s without IMU samples -> range-only (constant-velocity) mode
  double zupt_max_speed = 0.03;  // m/s: ZUPT only if the filter agrees the target is slow
  double zupt_max_accel = 0.05;  // m/s^2: ZUPT only if the filter's world acceleration is small
  int zupt_every = 10;           // apply the static updates on every n-th IMU sample
  bool zupt = true;              // zero-velocity / zero-rate updates when the IMU is still
  ekf::ImuEkfConfig ekf;
  ekf::ConstantVelocityConfig cv;
  ekf::StaticDetectorConfig static_detector;
};

}  // namespace uwbfuse::fusion
