#include "server/pipeline/tag_settings.h"

namespace uwbfuse::pipeline {

std::optional<fusion::PlaneSide> parse_plane_side(std::string_view text) {
  for (const auto side : {fusion::PlaneSide::Floor, fusion::PlaneSide::Below, fusion::PlaneSide::Above})
    if (text == fusion::to_string(side)) return side;
  return std::nullopt;
}

fusion::TagConfig apply(const TagSettings& s, fusion::TagConfig site) {
  if (s.lever_arm) site.imu.lever_arm = *s.lever_arm;
  if (s.anchor_bias_sigma) {
    site.estimate_anchor_biases = true;
    site.init_sigma_anchor_bias = *s.anchor_bias_sigma;
  }
  if (s.anchor_plane_side) site.anchor_plane_side = *s.anchor_plane_side;
  if (s.tag_height) site.tag_height = *s.tag_height;
  if (s.use_imu) site.use_imu = *s.use_imu;
  return site;
}

}  // namespace uwbfuse::pipeline
