#pragma once
// A survey's layout is in its own frame (first anchor at the origin, second on +x); the site's
// anchors are in the building's. The rigid 2D transform (rotation about z, translation, and a
// reflection where that fits better; no scale: ranges fix the scale) that best puts the surveyed
// positions onto the configured ones in least squares (2D Procrustes, closed form), so that an
// applied survey keeps the fixes in the building's frame. z is left as it is: heights are given
// in the site's frame (or estimated from the ranges).
#include <vector>

#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::survey {

struct FrameFit {
  bool ok = false;            // at least two points with a spread (else no rotation is defined)
  double rotation_rad = 0.0;  // about +z, applied after the reflection
  bool reflected = false;     // y -> -y first (the survey's third anchor on the other side)
  Vec3 translation = Vec3::Zero();  // m, z = 0
  double rms_m = 0.0;         // m, horizontal, over the points fitted
  int points = 0;

  // `p` (survey frame) in the configured frame.
  Vec3 apply(const Vec3& p) const;
  // A per-axis 1-sigma rotated with the point (x and y mix; z unchanged).
  Vec3 apply_sigma(const Vec3& sigma) const;
};

// `from[k]` should land on `to[k]` (same size, matched pairs; x and y used).
FrameFit fit_rigid_2d(const std::vector<Vec3>& from, const std::vector<Vec3>& to);

}  // namespace uwbfuse::fusion::survey
