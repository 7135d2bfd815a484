#pragma once
// The plane of nearly coplanar anchors, if they are: a tag and its mirror image through that
// plane have the same ranges, so a range-only filter must be kept on one side of it.
#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::rangeonly {

struct AnchorPlane {
  bool valid = false;
  Vec3 centroid = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();  // unit, oriented +z (or +x for a vertical plane)
  // Coplanar: the smallest spread of the anchors is below 1e-4 of the largest, the middle not.
  static AnchorPlane fit(const Vec3* anchors, int n);
  double signed_distance(const Vec3& p) const { return normal.dot(p - centroid); }
};

}  // namespace uwbfuse::fusion::rangeonly
