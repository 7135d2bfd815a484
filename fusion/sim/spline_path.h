#pragma once
// A ground vehicle's route in the plane as a uniform cubic B-spline: C2 in its parameter, so a
// vehicle driving it has continuous acceleration and (heading = tangent) continuous yaw rate.
// The route is given as a polyline of corners; straight runs are filled with control points
// about `spacing` apart, so the spline is exactly straight along them and rounds each corner.
// Near an inner corner (within corner_zone) the spacing shrinks smoothly to corner_spacing: a
// uniform spline's speed |dC/du| is about the local spacing, so a vehicle driving u at a steady
// rate slows into the corner and speeds up out of it by itself; a 90 deg corner is rounded with a
// radius of about corner_spacing / 2.8 and passed at 0.7 corner_spacing / spacing of the cruise
// speed. Phantom end points
// 2 P0 - P1 make the spline start exactly at the first point with tangent P1 - P0 != 0 and zero
// curvature, so the heading at the ends is the first and last leg's direction.
#include <Eigen/Core>
#include <vector>

#include "fusion/sim/jet.h"

namespace uwbfuse::fusion::sim {

using Vec2 = Eigen::Vector2d;

class SplinePath {
 public:
  // corners: at least two points, consecutive ones distinct. spacing, corner_spacing: m, > 0;
  // corner_zone: m (0: uniform spacing).
  SplinePath(const std::vector<Vec2>& corners, double spacing, double corner_spacing = 0.0,
             double corner_zone = 0.0);

  double spans() const { return static_cast<double>(ctrl_.size() - 3); }  // parameter range [0, spans]
  // Position and its derivative with respect to the parameter u (a jet: its time derivatives
  // follow from u's).
  void eval(const Jet& u, Jet& x, Jet& y) const;
  void tangent(const Jet& u, Jet& dx, Jet& dy) const;  // dC/du
  // Plain values for planning (speed and acceleration limits).
  Vec2 point(double u) const;
  Vec2 d1(double u) const;  // dC/du
  Vec2 d2(double u) const;  // d2C/du2
  double start_heading() const;  // rad, direction of travel at u = 0
  double end_heading() const;    // rad, at u = spans

 private:
  int span_of(double u) const;
  std::vector<Vec2> ctrl_;  // with the phantom end points
};

}  // namespace uwbfuse::fusion::sim
