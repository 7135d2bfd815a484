// The building blocks of the site scenarios' motion: jet arithmetic against closed-form
// derivatives, the cruise profile's limits and smoothness, the spline route, the ground plan.
#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "fusion/sim/ground_plan.h"
#include "fusion/sim/jet.h"
#include "fusion/sim/motion_profile.h"
#include "fusion/sim/spline_path.h"

using namespace uwbfuse::fusion;
using namespace uwbfuse::fusion::sim;

namespace {
void check_jet(const Jet& j, double d0, double d1, double d2, double d3) {
  CHECK(j.d(0) == Approx(d0).margin(1e-12));
  CHECK(j.d(1) == Approx(d1).margin(1e-12));
  CHECK(j.d(2) == Approx(d2).margin(1e-12));
  CHECK(j.d(3) == Approx(d3).margin(1e-12));
}
}  // namespace

TEST_CASE("jets carry exact first to third derivatives through every operation", "[sim][jet]") {
  for (const double t0 : {-1.3, 0.2, 0.7, 2.5}) {
    const Jet t = Jet::variable(t0);
    check_jet(t * t * t, t0 * t0 * t0, 3 * t0 * t0, 6 * t0, 6);
    check_jet(sin(2.0 * t), std::sin(2 * t0), 2 * std::cos(2 * t0), -4 * std::sin(2 * t0), -8 * std::cos(2 * t0));
    check_jet(cos(t), std::cos(t0), -std::sin(t0), -std::cos(t0), std::sin(t0));
    const double q = 1 + t0 * t0;
    check_jet(sqrt(Jet(1.0) + t * t), std::sqrt(q), t0 / std::sqrt(q), 1 / std::pow(q, 1.5), -3 * t0 / std::pow(q, 2.5));
    const double u = 3.0 + t0;
    check_jet(Jet(1.0) / (Jet(3.0) + t), 1 / u, -1 / (u * u), 2 / (u * u * u), -6 / (u * u * u * u));
    // atan2(sin 3t, cos 3t) = 3t (modulo 2 pi)
    const Jet a = atan2(sin(3.0 * t), cos(3.0 * t));
    CHECK(std::remainder(a.d(0) - 3 * t0, 2 * std::numbers::pi) == Approx(0.0).margin(1e-12));
    CHECK(a.d(1) == Approx(3.0));
    CHECK(a.d(2) == Approx(0.0).margin(1e-10));
    CHECK(a.d(3) == Approx(0.0).margin(1e-10));
  }
  // d/dt loses the top order, and says so.
  const Jet v = (Jet::variable(1.0) * Jet::variable(1.0)).dt();
  CHECK(v.d(0) == 2.0);
  CHECK(v.d(1) == 2.0);
  CHECK(std::isnan(v.d(3)));
}

TEST_CASE("cruise profile: from rest to rest, within its rate and acceleration limits, smooth", "[sim][profile]") {
  for (const double D : {0.3, 2.0, 25.0}) {
    const CruiseProfile p(D, 1.5, 0.8);
    INFO("distance " << D);
    CHECK(p.at(Jet::variable(0.0)).d(0) == 0.0);
    CHECK(p.at(Jet::variable(p.duration())).d(0) == Approx(D));
    double vmax = 0.0, amax = 0.0;
    Jet prev = p.at(Jet::variable(0.0));
    const int n = 20000;
    double max_jump_a = 0.0;
    for (int i = 1; i <= n; ++i) {
      const Jet x = p.at(Jet::variable(p.duration() * i / n));
      vmax = std::max(vmax, x.d(1));
      amax = std::max(amax, std::abs(x.d(2)));
      CHECK(x.d(1) >= -1e-12);  // never backwards
      max_jump_a = std::max(max_jump_a, std::abs(x.d(2) - prev.d(2)));
      prev = x;
    }
    CHECK(vmax <= 1.5 + 1e-9);
    CHECK(amax <= 0.8 + 1e-9);
    CHECK(max_jump_a < 0.01);  // no acceleration step anywhere, ramps and cruise included
    if (D == 25.0) CHECK(vmax == Approx(1.5));  // long enough to cruise
    // At both ends at rest, with zero acceleration and jerk.
    for (const double te : {0.0, p.duration()}) {
      const Jet x = p.at(Jet::variable(te + (te == 0.0 ? 1e-9 : -1e-9)));
      CHECK(std::abs(x.d(1)) < 1e-9);
      CHECK(std::abs(x.d(2)) < 1e-6);
      CHECK(std::abs(x.d(3)) < 1e-3);
    }
  }
}

TEST_CASE("spline route: through its end points, straight along the runs, slowing at corners", "[sim][spline]") {
  const std::vector<Vec2> corners{Vec2(0, 0), Vec2(10, 0), Vec2(10, 6)};
  const SplinePath path(corners, 2.0, 0.8, 3.0);
  CHECK((path.point(0.0) - corners.front()).norm() < 1e-12);
  CHECK((path.point(path.spans()) - corners.back()).norm() < 1e-12);
  CHECK(path.start_heading() == Approx(0.0).margin(1e-12));
  CHECK(path.end_heading() == Approx(std::numbers::pi / 2));
  double min_speed = 1e9, straight_speed = 0.0;
  for (double u = 0.0; u <= path.spans(); u += 0.01) {
    const Vec2 p = path.point(u);
    if (p.x() < 6.0) CHECK(std::abs(p.y()) < 1e-12);  // exactly on the first run away from the corner
    if (p.x() < 6.0) straight_speed = std::max(straight_speed, path.d1(u).norm());
    if ((p - corners[1]).norm() < 1.0) min_speed = std::min(min_speed, path.d1(u).norm());
  }
  CHECK(straight_speed == Approx(2.0).epsilon(0.15));  // |dC/du| ~ the spacing
  CHECK(min_speed < 0.8);                              // ~0.7 corner spacing at the corner
}

TEST_CASE("ground plan: heading along the velocity, turns in place, lifts while standing", "[sim][ground]") {
  GroundLimits lim;
  GroundPlan plan(Vec2(1, 1), 0.9, 0.0, lim);
  plan.stop(1.0);
  plan.drive(SplinePath({Vec2(1, 1), Vec2(4, 1), Vec2(4, 5)}, 1.0, 0.6, 1.5));
  plan.lift_to(2.0);
  plan.drive(SplinePath({Vec2(4, 5), Vec2(4, 2)}, 1.0), /*reverse=*/true);  // backs out: no turn
  plan.drive(SplinePath({Vec2(4, 2), Vec2(1, 2)}, 1.0));                    // turns in place first
  const GroundMotion m(plan);
  bool turned_in_place = false, reversed = false, lifted = false;
  for (double t = 0.0; t < plan.end_time(); t += 0.01) {
    const Kinematics k = m.at(t);
    const Vec3 x_body = k.R.col(0);
    const double vh = k.v.head<2>().norm();
    if (vh > 1e-3) {
      // Non-holonomic: no sideways velocity, forward or backward along body x.
      CHECK(std::abs(x_body.cross(k.v).z()) < 1e-9 * std::max(1.0, vh) + 1e-9);
      if (x_body.dot(k.v) < 0.0) reversed = true;
    }
    if (std::abs(k.omega_b.z()) > 0.3 && vh < 1e-12) turned_in_place = true;
    if (std::abs(k.v.z()) > 1e-6) {
      lifted = true;
      CHECK(vh < 1e-12);  // the mast moves only while standing
    }
  }
  CHECK(turned_in_place);
  CHECK(reversed);
  CHECK(lifted);
  CHECK((m.at(plan.end_time() + 1.0).p - Vec3(1, 2, 2.0)).norm() < 1e-12);
}
