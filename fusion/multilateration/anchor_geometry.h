#pragma once
// What the anchors' layout allows: the plane they (nearly) share, whether a tag's mirror image
// through it fits the ranges as well as the tag (coplanar anchors: ceiling, wall, a drone's pad),
// whether they stand nearly on a line (a corridor: the angle about the line is unobservable),
// and which side of the plane a site's tags start on (TagConfig::anchor_plane_side).
#include <span>

#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::multilateration {

struct AnchorGeometry {
  int n = 0;
  Vec3 centroid = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();  // unit, of the best-fit plane, oriented +z (or +x if vertical)
  Vec3 axis = Vec3::UnitX();    // unit, the anchors' main direction (a corridor's line)
  double thickness = 0.0;       // m, RMS distance of the anchors from their plane
  double width = 0.0;           // m, RMS spread across the main direction, within the plane
  double extent = 0.0;          // m, RMS spread along the main direction
  // Coplanar: thickness below kCoplanarThickness, so a tag and its mirror through the plane
  // give ranges that differ by less than a DW1000 range's noise at room scale. Anchors on a line
  // have no plane of their own: the ranges fix only the distance along the line and from it,
  // never the angle about it. For a line that is not vertical the plane is taken as the one
  // through the line that is closest to horizontal (normal = the vertical made orthogonal to
  // the line), so "the floor side" keeps its meaning; the angle about the line stays unknown
  // (see lateral_variance).
  bool coplanar = false;
  bool collinear = false;       // width below kCollinearRatio of the extent (or < 3 anchors)

  static constexpr double kCoplanarThickness = 0.15;  // m
  static constexpr double kCollinearRatio = 0.1;

  static AnchorGeometry fit(std::span<const Vec3> anchors);
  double signed_distance(const Vec3& p) const { return normal.dot(p - centroid); }
  // For collinear anchors: the direction about the line at p (unit; zero when p is on the line
  // or the anchors are not collinear) and p's distance from the line (m).
  Vec3 lateral(const Vec3& p, double& radius) const;
  Vec3 mirror(const Vec3& p) const { return p - 2.0 * signed_distance(p) * normal; }
};

}  // namespace uwbfuse::fusion::multilateration
