#pragma once
// `hall`: a 32 m x 16 m warehouse with three rows of 6 m racks along x, four aisles between them
// and the walls, and cross aisles at both ends. Seven anchors on walls, columns and a rack top at
// 2.4-7.8 m (not coplanar). A lift truck carries the tag unit (IMU and antenna together) on its
// mast carriage: it drives from pick to pick along the aisles (up to 2 m/s, rounding the corners
// into and out of the cross aisles; a pick behind it in the same aisle often in reverse, heading
// then opposite to the velocity), and at each pick stands, raises the carriage, holds, lowers it.
#include <cstdint>
#include <memory>

#include "fusion/sim/ground_plan.h"
#include "fusion/sim/site.h"

namespace uwbfuse::fusion::sim {

struct HallConfig {
  double carriage_low_m = 1.0;                // tag unit height while driving, m
  double lift_min_m = 2.0, lift_max_m = 5.0;  // raised height at a pick, m
  double hold_min_s = 2.0, hold_max_s = 5.0;  // s raised
  double pause_min_s = 1.0, pause_max_s = 2.0;  // s standing before lifting and after lowering
  double pick_x_min_m = 6.0, pick_x_max_m = 26.0;  // picks along the racks, m
  double same_aisle_probability = 0.4;        // the next pick is in the same aisle,
  double near_pick_min_m = 2.0, near_pick_max_m = 8.0;  // this far along it (m), either way
  double reverse_probability = 0.8;           // a pick behind the truck in its aisle: backs up
  double first_stop_s = 3.0;                  // s
  double spline_spacing_m = 3.0;              // m, control points along the aisles
  double corner_spacing_m = 1.6;              // m, at a corner: rounded with r ~ 0.6 m, passed slowly
  double corner_zone_m = 5.0;                 // m
  GroundLimits limits{2.0, 1.2, 0.8, 1.5, 0.45, 0.6};  // m/s, m/s^2, rad/s, rad/s^2, mast m/s, m/s^2
};

Site hall_site();  // anchors and the racks (obstacles for anchor-to-anchor line of sight)
std::unique_ptr<Motion> hall_motion(const HallConfig& c, double duration_s, std::uint64_t seed);

}  // namespace uwbfuse::fusion::sim
