#pragma once
// `corridor`: a 46 m x 2.4 m corridor with eight anchors on the 2.7 m ceiling along its centre
// line, each a few cm off it sideways and in height (nearly collinear: the position across the
// corridor and the height are poorly determined by the ranges, only their combination). A person
// with the tag on the shoulder walks end to end and back, pausing now and then, turning round in
// place at the ends, drifting across the corridor from leg to leg. Walking adds the gait: a
// vertical bob at the step frequency, a sideways sway and a torso yaw at half of it and a pitch
// nod, all growing with the squared walking speed (none when standing).
#include <cstdint>
#include <memory>

#include "fusion/sim/ground_plan.h"
#include "fusion/sim/site.h"

namespace uwbfuse::fusion::sim {

struct CorridorConfig {
  double imu_height_m = 1.45;                // tag on the shoulder, m
  double x_min_m = 2.0, x_max_m = 44.0;      // turning points, m
  double y_min_m = 0.7, y_max_m = 1.7;       // walking line across the corridor, m
  int pauses_min = 1, pauses_max = 3;        // pauses per traverse
  double pause_min_s = 1.5, pause_max_s = 5.0;  // s
  double first_stop_s = 3.0;                 // s
  double spline_spacing_m = 1.0;             // m
  double step_hz = 1.8;                      // Hz, steps per second at full walking speed
  double bob_m = 0.025;                      // m, vertical amplitude
  double sway_m = 0.02;                      // m, sideways amplitude
  double torso_yaw_deg = 3.0, torso_pitch_deg = 1.5;  // deg amplitudes
  GroundLimits limits{1.3, 0.8, 1.5, 3.0, 0.0, 0.0};  // m/s, m/s^2, rad/s, rad/s^2
};

Site corridor_site();

class CorridorMotion : public Motion {
 public:
  CorridorMotion(const CorridorConfig& c, double duration_s, std::uint64_t seed);
  JetPose pose(const Jet& t) const override;

 private:
  CorridorConfig cfg_;
  GroundPlan plan_;
};

}  // namespace uwbfuse::fusion::sim
