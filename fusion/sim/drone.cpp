#include "fusion/sim/drone.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "fusion/sim/random.h"
#include "fusion/sim/motion_profile.h"

namespace uwbfuse::fusion::sim {

Site drone_site() {
  // Tripods around the pad; their heads differ by a few cm (not quite coplanar).
  return Site{{Vec3(0.50, 0.50, 0.43), Vec3(5.50, 0.45, 0.47), Vec3(5.45, 5.55, 0.44), Vec3(0.55, 5.50, 0.49)}, {}};
}

DroneMotion::DroneMotion(const DroneConfig& c, double duration_s, double gravity, std::uint64_t seed)
    : cfg_(c), g_(gravity) {
  Rng rng(seed);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * rng.uniform(); };
  const double deg = std::numbers::pi / 180.0;
  p_ = Vec3(c.pad.x(), c.pad.y(), c.ground_imu_height_m);
  yaw_ = uniform(-std::numbers::pi, std::numbers::pi);
  hold(c.ground_s);
  takeoff_ = t_end_;
  move(Vec3(p_.x(), p_.y(), uniform(c.altitude_min_m, c.altitude_max_m)), yaw_, c.max_climb, c.max_climb_accel);
  hold(uniform(c.hover_min_s, c.hover_max_s));
  // The time to come home from p and land, to know when to stop adding legs.
  auto home_time = [&](const Vec3& p) {
    const Vec3 over_pad(c.pad.x(), c.pad.y(), p.z());
    return CruiseProfile((over_pad - p).norm(), c.max_speed, c.max_accel).duration() + c.hover_max_s +
           CruiseProfile(p.z() - c.ground_imu_height_m, c.max_climb, c.max_climb_accel).duration() + c.landed_s;
  };
  while (true) {
    Vec3 q(uniform(c.area_min_m, c.area_max_m), uniform(c.area_min_m, c.area_max_m),
           uniform(c.altitude_min_m, c.altitude_max_m));
    for (int tries = 0; tries < 100 && (q - p_).norm() < c.min_leg_m; ++tries)
      q = Vec3(uniform(c.area_min_m, c.area_max_m), uniform(c.area_min_m, c.area_max_m),
               uniform(c.altitude_min_m, c.altitude_max_m));
    const double dyaw = uniform(-c.max_yaw_change_deg, c.max_yaw_change_deg) * deg;
    const double hover = uniform(c.hover_min_s, c.hover_max_s);
    const double leg = CruiseProfile((q - p_).norm(), c.max_speed, c.max_accel).duration();
    if (t_end_ + leg + hover + home_time(q) > duration_s) break;
    move(q, yaw_ + dyaw, c.max_speed, c.max_accel);
    hold(hover);
  }
  move(Vec3(c.pad.x(), c.pad.y(), p_.z()), yaw_, c.max_speed, c.max_accel);
  hold(uniform(c.hover_min_s, c.hover_max_s));
  move(Vec3(c.pad.x(), c.pad.y(), c.ground_imu_height_m), yaw_, c.max_climb, c.max_climb_accel);
  touchdown_ = t_end_;
  hold(std::max(c.landed_s, duration_s - t_end_));
}

void DroneMotion::move(const Vec3& to, double yaw_to, double max_speed, double max_accel) {
  if ((to - p_).norm() < 1e-9) return;
  const CruiseProfile prof((to - p_).norm(), max_speed, max_accel);
  segs_.push_back({t_end_, prof.duration(), p_, to, yaw_, yaw_to, prof});
  t_end_ += prof.duration();
  p_ = to;
  yaw_ = yaw_to;
}

void DroneMotion::hold(double seconds) {
  if (!(seconds > 0.0)) return;
  segs_.push_back({t_end_, seconds, p_, p_, yaw_, yaw_, {}});
  t_end_ += seconds;
}

JetPose DroneMotion::pose(const Jet& t) const {
  auto it = std::upper_bound(segs_.begin(), segs_.end(), t.value(),
                             [](double tt, const Segment& s) { return tt < s.t0; });
  const Segment& s = it == segs_.begin() ? segs_.front() : *(it - 1);
  // Fraction of the leg done: position on the straight line, and the yaw with it.
  const Jet prof = s.profile.distance() > 0.0 ? s.profile.at(t - Jet(s.t0)) / s.profile.distance() : Jet(0.0);
  JetPose out;
  for (int i = 0; i < 3; ++i) out.p[i] = Jet(s.p0[i]) + (s.p1[i] - s.p0[i]) * prof;
  const Jet yaw = Jet(s.yaw0) + (s.yaw1 - s.yaw0) * prof;
  // Thrust direction = body z: the rotors must supply a + g z_w (drag neglected). Sitting on the
  // floor a = 0, so the drone is level there too.
  const JVec3 a = dt(dt(out.p));
  const JVec3 z_b = normalized({a[0], a[1], a[2] + Jet(g_)});
  Jet sy, cy;
  sincos(yaw, sy, cy);
  const JVec3 y_b = normalized(cross(z_b, JVec3{cy, sy, Jet(0.0)}));
  const JVec3 x_b = cross(y_b, z_b);
  out.R = from_columns(x_b, y_b, z_b);
  return out;
}

double DroneMotion::rotor_speed(double t) const {
  const double start = takeoff_ - cfg_.spin_up_s;
  if (t < start) return 0.0;
  if (t < takeoff_) return (t - start) / cfg_.spin_up_s;  // running up on the floor
  if (t <= touchdown_) {
    // Thrust scales with rotor speed squared: speed = sqrt(|a + g| / g) (1 at hover).
    const Kinematics k = at(t);
    return std::sqrt((k.a + Vec3(0.0, 0.0, g_)).norm() / g_);
  }
  return std::max(0.0, 1.0 - (t - touchdown_) / cfg_.spin_down_s);
}

}  // namespace uwbfuse::fusion::sim
