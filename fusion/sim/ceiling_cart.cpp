#include "fusion/sim/ceiling_cart.h"

#include <numbers>

#include "fusion/sim/random.h"

namespace uwbfuse::fusion::sim {

Site ceiling_cart_site() {
  // Four near the corners and one on the long wall, all at the ceiling height.
  constexpr double kCeiling = 2.75;  // m
  return Site{{Vec3(0.30, 0.25, kCeiling), Vec3(7.70, 0.35, kCeiling), Vec3(7.65, 5.70, kCeiling),
               Vec3(0.35, 5.75, kCeiling), Vec3(4.05, 5.80, kCeiling)},
              {}};
}

std::unique_ptr<Motion> ceiling_cart_motion(const CeilingCartConfig& c, double duration_s, std::uint64_t seed) {
  Rng rng(seed);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * rng.uniform(); };
  auto waypoint = [&] { return Vec2(uniform(c.x_min_m, c.x_max_m), uniform(c.y_min_m, c.y_max_m)); };
  Vec2 p = waypoint();
  GroundPlan plan(p, c.imu_height_m, uniform(-std::numbers::pi, std::numbers::pi), c.limits);
  plan.stop(c.first_stop_s);
  int straight_legs = 0;
  while (true) {
    Vec2 q = waypoint();
    for (int tries = 0; tries < 100 && (q - p).norm() < c.min_leg_m; ++tries) q = waypoint();
    std::vector<Vec2> corners{p};
    // Never more than two straight legs in a row: every run has some driving round corners.
    const bool dogleg = rng.uniform() < c.dogleg_probability || straight_legs >= 2;
    const Vec2 corner = rng.uniform() < 0.5 ? Vec2(q.x(), p.y()) : Vec2(p.x(), q.y());
    if (dogleg && (corner - p).norm() > 0.5 && (q - corner).norm() > 0.5) corners.push_back(corner);
    straight_legs = corners.size() == 1 ? straight_legs + 1 : 0;
    corners.push_back(q);
    const double pause_a = uniform(c.pause_min_s, c.pause_max_s), pause_b = uniform(c.pause_min_s, c.pause_max_s);
    const SplinePath path(corners, c.spline_spacing_m, c.corner_spacing_m, c.corner_zone_m);
    GroundPlan leg = plan.continuation();
    leg.turn_to(path.start_heading());
    leg.stop(pause_b);
    leg.drive(path);
    leg.stop(pause_a);
    if (plan.end_time() + leg.end_time() > duration_s) break;
    plan.append(leg);
    p = q;
  }
  plan.stop(duration_s - plan.end_time());
  return std::make_unique<GroundMotion>(std::move(plan));
}

}  // namespace uwbfuse::fusion::sim
