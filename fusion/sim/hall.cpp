#include "fusion/sim/hall.h"

#include <array>
#include <cmath>

#include "fusion/sim/random.h"

namespace uwbfuse::fusion::sim {
namespace {

constexpr std::array<double, 4> kAisleY{1.8, 6.1, 9.9, 14.2};  // aisle centre lines, m
constexpr std::array<double, 2> kCrossX{2.5, 29.5};            // cross aisles at the rack ends, m

}  // namespace

Site hall_site() {
  Site s;
  s.anchors = {Vec3(0.30, 0.30, 2.40),  Vec3(16.00, 0.20, 7.80), Vec3(31.70, 0.30, 4.50),
               Vec3(31.70, 15.70, 6.60), Vec3(16.00, 15.80, 3.20), Vec3(0.30, 15.70, 5.40),
               Vec3(16.00, 8.00, 7.00)};  // the last on a column above the middle rack row
  for (const double y0 : {3.6, 7.4, 11.2}) s.obstacles.push_back(Box{Vec3(5.0, y0, 0.0), Vec3(27.0, y0 + 1.2, 6.0)});
  return s;
}

std::unique_ptr<Motion> hall_motion(const HallConfig& c, double duration_s, std::uint64_t seed) {
  Rng rng(seed);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * rng.uniform(); };
  int aisle = static_cast<int>(rng.uniform() * kAisleY.size()) % 4;
  Vec2 p(kCrossX[0] + 1.0, kAisleY[aisle]);
  GroundPlan plan(p, c.carriage_low_m, 0.0, c.limits);  // facing down the aisle (+x)
  plan.stop(c.first_stop_s);
  while (true) {
    const bool stay = rng.uniform() < c.same_aisle_probability;
    const int other = static_cast<int>(rng.uniform() * kAisleY.size()) % 4;
    const int to_aisle = stay ? aisle : other;
    double x = uniform(c.pick_x_min_m, c.pick_x_max_m);
    const double step = uniform(c.near_pick_min_m, c.near_pick_max_m);
    const double u_side = rng.uniform(), u_reverse = rng.uniform();  // drawn in every branch
    if (to_aisle == aisle) {
      // The next slot along the same rack, either way (turned back at the rack ends).
      x = p.x() + (u_side < 0.5 ? step : -step);
      if (x > c.pick_x_max_m || x < c.pick_x_min_m) x = 2.0 * p.x() - x;
    }
    const Vec2 q(x, kAisleY[to_aisle]);
    std::vector<Vec2> corners{p};
    bool reverse = false;
    if (to_aisle == aisle) {
      // Backs up rather than turning round, when the pick is behind it.
      const bool behind = std::cos(plan.yaw()) * (q.x() - p.x()) < 0.0;
      reverse = u_reverse < c.reverse_probability && behind;
    } else {
      // Round the nearer rack end: down this aisle to the cross aisle, along it, back up the next.
      const double xe = std::abs(p.x() - kCrossX[0]) + std::abs(q.x() - kCrossX[0]) <
                                std::abs(p.x() - kCrossX[1]) + std::abs(q.x() - kCrossX[1])
                            ? kCrossX[0]
                            : kCrossX[1];
      corners.emplace_back(xe, p.y());
      corners.emplace_back(xe, q.y());
    }
    corners.push_back(q);
    const double pause_a = uniform(c.pause_min_s, c.pause_max_s), pause_b = uniform(c.pause_min_s, c.pause_max_s);
    const double lift = uniform(c.lift_min_m, c.lift_max_m), hold = uniform(c.hold_min_s, c.hold_max_s);
    GroundPlan leg = plan.continuation();
    leg.drive(SplinePath(corners, c.spline_spacing_m, c.corner_spacing_m, c.corner_zone_m), reverse);
    leg.stop(pause_a);
    leg.lift_to(lift);
    leg.stop(hold);
    leg.lift_to(c.carriage_low_m);
    leg.stop(pause_b);
    if (plan.end_time() + leg.end_time() > duration_s) break;
    plan.append(leg);
    p = q;
    aisle = to_aisle;
  }
  plan.stop(duration_s - plan.end_time());
  return std::make_unique<GroundMotion>(std::move(plan));
}

}  // namespace uwbfuse::fusion::sim
