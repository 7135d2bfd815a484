#pragma once
// `drone`: four anchors at about 0.45 m (a few cm apart in height) on the corners of a 5 m x 5 m
// area, a multirotor that sits on the floor at the pad in the middle (below the anchor plane),
// takes off through the plane, flies straight legs between hover points at 1.0-2.5 m (height
// changing from leg to leg), yawing slowly over each leg, comes back over the pad and lands.
// Each leg is a straight line with a cruise profile (motion_profile.h).
// Attitude is a multirotor's: body z along the thrust a + g z_w (so the tilt is atan(a_h / (g +
// a_z)) and the accelerometer reads only thrust, along body z), heading from the yaw plan. The
// profile's jerk is continuous, so the angular rate is too.
#include <cstdint>
#include <memory>

#include "fusion/sim/motion.h"
#include "fusion/sim/motion_profile.h"
#include "fusion/sim/site.h"
#include "fusion/sim/spline_path.h"

namespace uwbfuse::fusion::sim {

struct DroneConfig {
  Vec2 pad{3.0, 3.0};                 // take-off and landing point, m
  double ground_imu_height_m = 0.06;  // IMU above the floor when landed, m
  double ground_s = 4.0;              // on the floor before take-off, s
  double spin_up_s = 2.0;             // motors run up over this long before take-off, s
  double landed_s = 3.0;              // on the floor after landing, s
  double spin_down_s = 1.0;           // s
  double altitude_min_m = 1.0, altitude_max_m = 2.5;  // IMU height of the hover points, m
  double area_min_m = 1.0, area_max_m = 5.0;          // hover points' x and y, m
  double min_leg_m = 1.5;             // m
  double hover_min_s = 2.0, hover_max_s = 4.0;        // s at each hover point
  double max_speed = 1.5;             // m/s on a leg
  double max_accel = 2.0;             // m/s^2 on a leg (tilt up to about 11.5 deg)
  double max_climb = 0.7;             // m/s, take-off and landing
  double max_climb_accel = 1.2;       // m/s^2
  double max_yaw_change_deg = 45.0;   // per leg, drawn uniform in +-
};

Site drone_site();

class DroneMotion : public Motion {
 public:
  DroneMotion(const DroneConfig& c, double duration_s, double gravity, std::uint64_t seed);
  JetPose pose(const Jet& t) const override;
  double rotor_speed(double t) const override;
  double takeoff_time() const { return takeoff_; }
  double touchdown_time() const { return touchdown_; }
  double duration() const { return t_end_; }

 private:
  struct Segment {
    double t0, T;
    Vec3 p0, p1;
    double yaw0, yaw1;
    CruiseProfile profile;  // along the straight line p0 -> p1, m (none for a hover)
  };
  void move(const Vec3& to, double yaw_to, double max_speed, double max_accel);
  void hold(double seconds);

  DroneConfig cfg_;
  double g_;
  std::vector<Segment> segs_;
  Vec3 p_;
  double yaw_ = 0.0, t_end_ = 0.0, takeoff_ = 0.0, touchdown_ = 0.0;
};

}  // namespace uwbfuse::fusion::sim
