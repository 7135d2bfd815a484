#pragma once
// The estimator settings the reference experiment's operator gives: what is known about that
// setup beyond the anchors. With three coplanar anchors the tag's height and its common range
// offset trade against each other (docs/fusion.md, "The reference experiment"), so the tag
// riding the table at the anchors' height is stated, as is the kit's anchor calibration.
#include "fusion/engine/tag_config.h"

namespace uwbfuse::fusion::sim {

inline TagConfig paper_tag_config() {
  TagConfig c;
  c.tag_height = 0.3;               // m: the vehicle's antenna, on the anchors' table
  c.init_sigma_anchor_bias = 0.01;  // m: the kit's anchors calibrated (residuals 7 mm, docs/simulator.md)
  return c;
}

}  // namespace uwbfuse::fusion::sim
