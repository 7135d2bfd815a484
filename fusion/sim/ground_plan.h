#pragma once
// A non-holonomic ground vehicle's plan (cart, lift truck, walking person): a sequence of
// rest-to-rest moves, each timed by a cruise profile (motion_profile.h):
//   Stop  stand still;
//   Turn  turn in place about the reference point (a differential drive / a person);
//   Drive along a SplinePath, heading = the path's tangent (or its opposite when reversing);
//   Lift  move the reference point vertically while standing (a lift truck's mast).
// Heading follows the velocity by construction; position and yaw are C2 (the spline's), C4 where
// moves meet.
// Built once at construction; pose() is a binary search and a few jet operations.
#include <vector>

#include "fusion/sim/motion.h"
#include "fusion/sim/motion_profile.h"
#include "fusion/sim/spline_path.h"

namespace uwbfuse::fusion::sim {

struct GroundLimits {
  double max_speed = 1.0;       // m/s along the path
  double max_accel = 0.5;       // m/s^2, tangential and centripetal together
  double max_yaw_rate = 1.0;    // rad/s, turns in place
  double max_yaw_accel = 2.0;   // rad/s^2
  double max_lift_speed = 0.4;  // m/s, mast
  double max_lift_accel = 0.5;  // m/s^2
};

class GroundPlan {
 public:
  GroundPlan(const Vec2& start, double z, double yaw, const GroundLimits& limits);

  void stop(double seconds);
  // Turns in place, the short way, to `heading` (rad); nothing if already there.
  void turn_to(double heading);
  // Drives the path (which must start at the current position); turns in place first if the
  // heading differs from the path's start direction (its opposite when reversing).
  void drive(const SplinePath& path, bool reverse = false);
  void lift_to(double z);
  // Appends another plan that starts where this one ends (its moves shifted in time). Plans are
  // built leg by leg this way: a leg is tried on its own and appended if it fits the duration.
  void append(const GroundPlan& next);
  // An empty plan starting from this one's end state, with the same limits.
  GroundPlan continuation() const { return GroundPlan(xy_, z_, yaw_, lim_); }

  double end_time() const { return t_end_; }
  const Vec2& xy() const { return xy_; }
  double z() const { return z_; }
  double yaw() const { return yaw_; }
  // The timing drive() gives a path: along its parameter u, the cruise rate and ramps that keep
  // the speed within max_speed and the acceleration (tangential and centripetal) within max_accel.
  CruiseProfile drive_profile(const SplinePath& path) const;

  // Reference point (x, y, z) and heading at jet time t; after the end, the final state.
  void pose(const Jet& t, JVec3& p, Jet& yaw) const;

 private:
  enum class Kind { Stop, Turn, Drive, Lift };
  struct Segment {
    Kind kind;
    double t0, T;
    Vec2 xy;
    double z, yaw;
    CruiseProfile profile;  // Turn: angle, rad; Lift: height, m; Drive: spline parameter
    double sign = 1.0;      // Turn: left (+1) or right; Lift: up (+1) or down
    int path = -1;          // Drive: index into paths_
    bool reverse = false;
  };
  GroundLimits lim_;
  std::vector<Segment> segs_;
  std::vector<SplinePath> paths_;
  Vec2 xy_;
  double z_, yaw_;
  double t_end_ = 0.0;
};

// A ground vehicle whose reference point is the IMU: R = Rz(heading).
class GroundMotion : public Motion {
 public:
  explicit GroundMotion(GroundPlan plan) : plan_(std::move(plan)) {}
  JetPose pose(const Jet& t) const override;
  const GroundPlan& plan() const { return plan_; }

 private:
  GroundPlan plan_;
};

}  // namespace uwbfuse::fusion::sim
