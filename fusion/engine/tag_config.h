#pragma once
// What one tag's estimator is told: every setting of TagEngine, with its unit and default
// (docs/fusion.md, "Settings"). The server keeps one per tag: the defaults, then the
// configuration file's site and tags[] entries. Defaults suit a site nobody has tuned: an
// uncalibrated tag and anchors, an unknown MEMS IMU, NLOS ranges, any anchor layout.
#include <limits>

#include "fusion/engine/heading_bank.h"
#include "fusion/engine/integrity_monitor.h"
#include "fusion/filter/imu_filter.h"
#include "fusion/filter/range_track.h"
#include "fusion/update/robust_weight.h"
#include "fusion/update/static_detector.h"
#include "fusion/update/updater_zero_velocity.h"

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
  // m: an explicit constraint for a tag at a known height (a cart's antenna, the paper's table).
  // NaN (the default): the height is estimated.
  double tag_height = std::numeric_limits<double>::quiet_NaN();
  // Coplanar anchors leave a tag's height known only up to its mirror through their plane: the
  // side a track starts on (docs/fusion.md, "Mirror policy"). Where a track starts, not a
  // constraint: continuity and the IMU carry the tag through the plane.
  PlaneSide anchor_plane_side = PlaneSide::Floor;
  double floor_z = 0.0;  // m, the floor's height in the anchors' frame (PlaneSide::Floor)
  bool use_imu = true;

  // Ranges. range_sigma is the white noise of one line-of-sight range (m): the filters' R. The
  // UWB-only per-cycle solution has no offset states, so its weights and covariance use the
  // total error of one uncorrected range, uwb_fix_range_sigma.
  double range_sigma = 0.05;          // m, at zero distance
  // m per m: a range's noise grows with distance (signal to noise falls): sigma(d) =
  // sqrt(range_sigma^2 + (range_sigma_per_m d)^2).
  double range_sigma_per_m = 0.0;
  double uwb_fix_range_sigma = 0.10;  // m
  update::RobustConfig robust;
  update::RangeUpdateOptions iterated;
  // The tag's common range offset c (its antenna delay; 1 DW1000 tick = 4.69 mm, an
  // uncalibrated kit is commonly 5-30 cm off) and each anchor's own bias b_k beyond it.
  bool estimate_range_offset = true;
  double init_sigma_range_offset = 0.1;  // m
  bool estimate_anchor_biases = true;
  double init_sigma_anchor_bias = 0.02;  // m, each anchor's own delay beyond the tag's c

  // The range-only track and the UWB/IMU filter.
  filter::TrackConfig track;
  filter::ImuFilterConfig imu;
  engine::HeadingBankConfig heading;
  update::ZeroVelocityConfig zupt;
  update::StaticDetectorConfig static_detector;
  engine::IntegrityConfig integrity;
  double imu_timeout = 0.5;  // s without IMU samples: the IMU filter is dropped
  double imu_retry = 2.0;    // s after the IMU filter was dropped before it is started again
  // The IMU filter becomes the output only while its recent range likelihood (an average of
  // min(nu^2, 9) + log S per range) is within this of the track's (hysteresis: back once better).
  double imu_loss_margin = 0.5;
  // Consecutive epochs the IMU filter may disagree with the track (horizontal Mahalanobis
  // distance beyond the 99.9 % gate) before it is dropped.
  int imu_disagreement_epochs = 30;

  // Output and quality (docs/fusion.md, "Quality").
  double output_sigma = 0.05;   // m: a new track's first fused fix once its horizontal sigma is below this (or stops shrinking)
  double quality_max_sigma = 0.3;  // m: sqrt(sxx + syy) above this -> degraded
  double quality_max_hdop = 10.0;  // horizontal DOP of the ranged anchors above this -> degraded
  double reinit_hold = 1.0;        // s: fixes are `reinit` this long after a (re-)initialisation
  // rad: how far about a line of anchors a fix may be, one sigma (the ranges cannot tell; the
  // floor side leaves about +-90 degrees).
  double collinear_angle_sigma = 0.7;
};

}  // namespace uwbfuse::fusion
