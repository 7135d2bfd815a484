#include "fusion/sim/corridor.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "fusion/sim/random.h"

namespace uwbfuse::fusion::sim {

Site corridor_site() {
  // 6.1 m apart on the centre line y = 1.2 m; mounting offsets of a few cm across and in height.
  constexpr double dy[8] = {0.03, -0.02, 0.04, -0.04, 0.01, -0.03, 0.02, -0.01};
  constexpr double dz[8] = {0.00, 0.01, -0.01, 0.00, 0.015, 0.00, -0.01, 0.005};
  Site s;
  for (int k = 0; k < 8; ++k) s.anchors.emplace_back(1.5 + 6.1 * k, 1.2 + dy[k], 2.70 + dz[k]);
  return s;
}

namespace {

GroundPlan corridor_plan(const CorridorConfig& c, double duration_s, std::uint64_t seed) {
  Rng rng(seed);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * rng.uniform(); };
  const bool from_low_end = rng.uniform() < 0.5;
  Vec2 p(from_low_end ? c.x_min_m : c.x_max_m, uniform(c.y_min_m, c.y_max_m));
  GroundPlan plan(p, c.imu_height_m, from_low_end ? 0.0 : std::numbers::pi, c.limits);
  plan.stop(c.first_stop_s);
  bool up = from_low_end;
  while (true) {
    // One traverse: legs between pause points in walking order, ending at the far end.
    const int pauses = c.pauses_min + static_cast<int>(rng.uniform() * (c.pauses_max - c.pauses_min + 1));
    std::vector<double> xs;
    for (int i = 0; i < pauses; ++i) xs.push_back(uniform(c.x_min_m + 3.0, c.x_max_m - 3.0));
    std::sort(xs.begin(), xs.end());
    if (!up) std::reverse(xs.begin(), xs.end());
    xs.push_back(up ? c.x_max_m : c.x_min_m);
    bool stopped = false;
    for (const double x : xs) {
      const Vec2 q(x, uniform(c.y_min_m, c.y_max_m));
      GroundPlan leg = plan.continuation();
      if ((q - p).norm() > 0.5) leg.drive(SplinePath({p, q}, c.spline_spacing_m));
      leg.stop(uniform(c.pause_min_s, c.pause_max_s));
      if (plan.end_time() + leg.end_time() > duration_s) {
        stopped = true;
        break;
      }
      plan.append(leg);
      p = plan.xy();
    }
    if (stopped) break;
    up = !up;  // the next drive turns round in place first
  }
  plan.stop(duration_s - plan.end_time());
  return plan;
}

}  // namespace

CorridorMotion::CorridorMotion(const CorridorConfig& c, double duration_s, std::uint64_t seed)
    : cfg_(c), plan_(corridor_plan(c, duration_s, seed)) {}

JetPose CorridorMotion::pose(const Jet& t) const {
  JVec3 base;
  Jet heading;
  plan_.pose(t, base, heading);
  // Gait strength: squared speed over squared full walking speed, smooth (unlike |v|) at rest.
  const JVec3 v = dt(base);
  const Jet gait = (v[0] * v[0] + v[1] * v[1]) / (cfg_.limits.max_speed * cfg_.limits.max_speed);
  const double w = 2.0 * std::numbers::pi * cfg_.step_hz;
  const double deg = std::numbers::pi / 180.0;
  Jet sh, ch;
  sincos(heading, sh, ch);
  const Jet bob = cfg_.bob_m * gait * sin(w * t);
  const Jet sway = cfg_.sway_m * gait * sin(0.5 * w * t);
  JetPose out;
  out.p = {base[0] - sh * sway, base[1] + ch * sway, base[2] + bob};
  const Jet yaw = heading + cfg_.torso_yaw_deg * deg * gait * sin(0.5 * w * t + Jet(0.5));
  const Jet pitch = cfg_.torso_pitch_deg * deg * gait * sin(w * t + Jet(1.0));
  out.R = rot_z(yaw) * rot_y(pitch);
  return out;
}

}  // namespace uwbfuse::fusion::sim
