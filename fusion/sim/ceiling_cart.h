#pragma once
// `ceiling-cart`: an 8 m x 6 m office/lab with five anchors on the 2.75 m ceiling (exactly
// coplanar: a tag's height is known from the ranges only up to its mirror image through the
// ceiling plane) and a tag on a cart at about 1 m. The cart (a differential drive, the IMU on its
// rotation centre) stands, turns in place towards the next waypoint, stands again and drives
// there, sometimes around a corner (an L-shaped route past furniture) that the spline rounds.
#include <cstdint>
#include <memory>

#include "fusion/sim/ground_plan.h"
#include "fusion/sim/site.h"

namespace uwbfuse::fusion::sim {

struct CeilingCartConfig {
  double imu_height_m = 0.85;                 // IMU above the floor, m
  double x_min_m = 1.0, x_max_m = 7.0;        // where the cart drives, m
  double y_min_m = 1.0, y_max_m = 5.0;
  double min_leg_m = 1.5;                     // waypoints at least this far apart, m
  double dogleg_probability = 0.4;            // an L-shaped route instead of a straight one
                                              // (and always after two straight ones)
  double first_stop_s = 3.0;                  // standing at the start, s
  double pause_min_s = 1.0, pause_max_s = 3.0;  // s, standing before and after each turn
  double spline_spacing_m = 1.0;              // control points along the route, m
  double corner_spacing_m = 0.7;              // m, near a corner: rounded with r ~ 0.25 m
  double corner_zone_m = 1.5;                 // m
  GroundLimits limits{0.8, 0.6, 1.2, 2.5, 0.0, 0.0};  // m/s, m/s^2, rad/s, rad/s^2
};

Site ceiling_cart_site();
std::unique_ptr<Motion> ceiling_cart_motion(const CeilingCartConfig& c, double duration_s, std::uint64_t seed);

}  // namespace uwbfuse::fusion::sim
