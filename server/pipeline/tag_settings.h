#pragma once
// What the configuration file (docs/configuration.md, "tags[]") says about one tag's estimator:
// only the settings it gives, each overriding the site's default fusion::TagConfig. Kept as
// optionals so that the file written back (to_json(LiveConfig)) says exactly what was given, and
// a setting left out follows the default (including a later change of the built-in one).
#include <optional>
#include <string_view>

#include "fusion/engine/tag_config.h"

namespace uwbfuse::pipeline {

// Heights (m) the configuration and the flags accept for tag_height and floor_z: far beyond any
// building, so only a unit slip (mm) or a typo is refused.
inline constexpr double kMaxHeight = 1000.0;
// m: an antenna further than this from its IMU is a typo.
inline constexpr double kMaxLeverArm = 10.0;
// m: the prior sigma of a per-anchor bias; a residual beyond 1 m is no bias but a wrong anchor.
inline constexpr double kMinAnchorBiasSigma = 1e-4, kMaxAnchorBiasSigma = 1.0;

// The names of fusion::PlaneSide as the file and the flags spell them.
inline constexpr const char* kPlaneSideNames = "floor, below, above";
// "floor" | "below" | "above"; nullopt for anything else.
std::optional<fusion::PlaneSide> parse_plane_side(std::string_view text);

struct TagSettings {
  std::optional<fusion::Vec3> lever_arm;   // m, the UWB antenna in the IMU's body frame (imu.lever_arm)
  // m, the prior sigma of each anchor's range bias; given = estimate them (estimate_anchor_biases).
  std::optional<double> anchor_bias_sigma;
  std::optional<fusion::PlaneSide> anchor_plane_side;  // where the track starts (mirror policy)
  std::optional<double> tag_height;        // m, a tag at a known height; absent = the default's
  std::optional<bool> use_imu;             // false: the range-only filter, IMU samples ignored

  bool operator==(const TagSettings&) const = default;
};

// `site` (the default for every tag) with the settings `s` gives.
fusion::TagConfig apply(const TagSettings& s, fusion::TagConfig site);

}  // namespace uwbfuse::pipeline
