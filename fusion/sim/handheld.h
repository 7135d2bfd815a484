#pragma once
// `handheld`: a 9 m x 7 m room with seven anchors around it at 0.5-2.7 m, and a rig held by a
// person who walks a loop round the room without ever stopping, waving it: the rig's offset from
// the walker and its yaw, pitch and roll are sums of sinusoids at incommensurate frequencies
// (drawn from the seed), so position and attitude change all the time in all three axes. The
// walker's speed varies along the loop; the step bob rides on top.
#include <cstdint>
#include <memory>

#include "fusion/sim/motion.h"
#include "fusion/sim/site.h"
#include "fusion/sim/spline_path.h"

namespace uwbfuse::fusion::sim {

struct HandheldConfig {
  Vec2 centre{4.5, 3.5};                  // the walker's loop (an ellipse), m
  double radius_x_m = 2.6, radius_y_m = 1.8;
  double walk_speed = 1.0;                // m/s, mean
  double speed_variation = 0.25;          // relative amplitude of the slow speed change
  double rig_height_m = 1.25;             // m, mean IMU height
  double reach_m = 0.35;                  // m, rig ahead of the walker
  double wave_m = 0.12;                   // m, amplitude of the arm's waving (per axis)
  double wave_deg = 25.0;                 // deg, amplitude of the rig's rotation (per axis)
  double step_hz = 1.9;                   // Hz
  double bob_m = 0.02;                    // m
};

Site handheld_site();

class HandheldMotion : public Motion {
 public:
  HandheldMotion(const HandheldConfig& c, std::uint64_t seed);
  JetPose pose(const Jet& t) const override;

 private:
  struct Wave {  // a * sin(2 pi f t + phase)
    double a, f, phase;
  };
  static Jet wave(const Wave& w, const Jet& t);
  HandheldConfig cfg_;
  double direction_ = 1.0, theta0_ = 0.0, speed_f_ = 0.05, speed_phase_ = 0.0;
  Wave fwd_[2], side_[2], up_[2], yaw_[2], pitch_[2], roll_[2];
};

}  // namespace uwbfuse::fusion::sim
