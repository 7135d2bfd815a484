// Each site's geometry and vehicle, as the scenario promises: ceiling anchors exactly coplanar
// with the tag below; the drone below the anchor plane, through it and back, tilted by its
// acceleration; corridor anchors nearly collinear; hall anchors at several heights and a truck
// that drives at up to 2 m/s and lifts only while standing; the cart non-holonomic.
#include <catch2/catch.hpp>
#include <cmath>

#include "sim_test_util.h"

using namespace uwbfuse::fusion;
using namespace uwbfuse::fusion::sim;
using namespace uwbfuse::fusion::sim::testing;

namespace {
// Sample the true state every 10 ms.
template <class F>
void each_state(const SiteScenario& sc, F&& f) {
  for (double t = 0.0; t <= sc.duration(); t += 0.01) f(t, sc.truth_at(t), sc.imu_kinematics(t));
}
}  // namespace

TEST_CASE("ceiling-cart: anchors exactly coplanar on the ceiling, the tag below, a non-holonomic cart", "[sim][geometry]") {
  SiteScenarioConfig c = default_site_config(SiteKind::CeilingCart);
  c.mount_rpy_deg.setZero();  // body x = the cart's forward direction
  SiteScenario sc(SiteKind::CeilingCart, c);
  const auto anchors = sc.anchors();
  REQUIRE(anchors.size() >= 4);
  REQUIRE(anchors.size() <= 6);
  for (const auto& a : anchors) CHECK(a.z() == anchors[0].z());  // exactly
  CHECK(anchors[0].z() >= 2.4);
  CHECK(anchors[0].z() <= 3.0);
  CHECK(centred_singular_values(anchors)[2] == 0.0);
  double zmin = 1e9, zmax = -1e9, vmax = 0.0;
  bool turned_standing = false, curved_drive = false, sideways = false;
  each_state(sc, [&](double, const TruthState& s, const Kinematics& k) {
    zmin = std::min(zmin, s.p.z());
    zmax = std::max(zmax, s.p.z());
    vmax = std::max(vmax, k.v.norm());
    if (std::abs(k.omega_b.z()) > 0.3 && k.v.norm() < 1e-12) turned_standing = true;
    if (std::abs(k.omega_b.z()) > 0.1 && k.v.norm() > 0.2) curved_drive = true;
    if (k.v.norm() > 1e-3 && std::abs(k.R.col(0).cross(k.v).z()) > 1e-9) sideways = true;
  });
  CHECK(zmax < anchors[0].z() - 1.0);  // well below the ceiling
  CHECK(zmin > 0.8);
  CHECK(zmax < 1.2);
  CHECK(turned_standing);  // turns in place while stopped
  CHECK(curved_drive);     // rounds the corners of L-shaped routes
  CHECK_FALSE(sideways);   // heading follows the velocity
  CHECK(vmax == Approx(c.cart.limits.max_speed).epsilon(0.01));
}

TEST_CASE("drone: starts on the floor below the anchor plane, climbs through it, lands", "[sim][geometry]") {
  SiteScenarioConfig c = default_site_config(SiteKind::Drone);
  c.mount_rpy_deg.setZero();  // the IMU's attitude is the airframe's
  SiteScenario sc(SiteKind::Drone, c);
  const auto anchors = sc.anchors();
  REQUIRE(anchors.size() == 4);
  double amin = 1e9, amax = -1e9;
  for (const auto& a : anchors) {
    amin = std::min(amin, a.z());
    amax = std::max(amax, a.z());
  }
  CHECK(amin >= 0.3);
  CHECK(amax <= 1.0);
  CHECK(amax - amin > 0.01);  // a few cm of spread: roughly, not exactly, coplanar
  CHECK(amax - amin < 0.10);
  const TruthState first = sc.truth_at(0.0), last = sc.truth_at(sc.duration());
  CHECK(first.p.z() < amin - 0.2);
  CHECK(last.p.z() < amin - 0.2);
  CHECK((last.imu_p - first.imu_p).head<2>().norm() < 1e-9);  // back on the pad
  double top = 0.0, worst_tilt_error = 0.0, tilt_max = 0.0;
  int crossings = 0;
  bool above = false;
  each_state(sc, [&](double, const TruthState& s, const Kinematics& k) {
    top = std::max(top, s.p.z());
    if ((s.p.z() > amax) != above) {
      ++crossings;
      above = !above;
    }
    // A multirotor's tilt follows its acceleration: tan(tilt) = |a_h| / (g + a_z).
    const double tilt = std::acos(std::clamp(k.R(2, 2), -1.0, 1.0));
    const double expected = std::atan2(k.a.head<2>().norm(), c.gravity + k.a.z());
    worst_tilt_error = std::max(worst_tilt_error, std::abs(tilt - expected));
    tilt_max = std::max(tilt_max, tilt);
  });
  CHECK(crossings >= 2);  // up through the plane and back down
  CHECK(top >= 1.0);
  CHECK(top <= 2.5 + c.lever_arm.z() + 1e-9);
  CHECK(worst_tilt_error < 1e-6);
  CHECK(tilt_max > 5.0 * M_PI / 180);
  CHECK(tilt_max <= std::atan(c.drone.max_accel / (c.gravity - c.drone.max_accel)) + 1e-9);
}

TEST_CASE("drone: the ideal accelerometer reads only thrust, along body z; vibration adds a few tenths", "[sim][geometry]") {
  SiteScenarioConfig c = default_site_config(SiteKind::Drone);
  c.mount_rpy_deg.setZero();
  make_ideal(c.imu);
  const Run ideal = run(SiteKind::Drone, c);
  for (const auto& e : ideal.imu) CHECK(e.imu.acc.head<2>().norm() < 1e-9);
  c.imu.vibration_accel_rms = 0.35;
  const Run shaken = run(SiteKind::Drone, c);
  SiteScenario sc(SiteKind::Drone, c);
  const auto& m = sc.motion();
  REQUIRE(shaken.imu.size() == ideal.imu.size());
  double sum2 = 0.0, n = 0.0, on_ground = 0.0;
  for (std::size_t i = 0; i < ideal.imu.size(); ++i) {
    const double rotor = m.rotor_speed(ideal.imu[i].imu_true_t);
    const double dz = shaken.imu[i].imu.acc.z() - ideal.imu[i].imu.acc.z();
    if (rotor == 0.0) on_ground = std::max(on_ground, std::abs(dz));
    if (std::abs(rotor - 1.0) < 0.05) {
      sum2 += dz * dz;
      n += 1;
    }
  }
  CHECK(on_ground == 0.0);                      // motors off: no vibration
  CHECK(std::sqrt(sum2 / n) == Approx(0.35).epsilon(0.15));  // RMS on z near hover
}

TEST_CASE("corridor: anchors nearly on a line along the ceiling, the walker covers its length", "[sim][geometry]") {
  SiteScenario sc(SiteKind::Corridor);
  const Vec3 s = centred_singular_values(sc.anchors());
  CHECK(s[1] < 0.01 * s[0]);
  CHECK(s[2] < 0.01 * s[0]);
  CHECK(s[1] > 0.0);  // a few cm off the line: not exactly collinear
  double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
  each_state(sc, [&](double, const TruthState& st, const Kinematics&) {
    xmin = std::min(xmin, st.p.x());
    xmax = std::max(xmax, st.p.x());
    ymin = std::min(ymin, st.p.y());
    ymax = std::max(ymax, st.p.y());
  });
  CHECK(xmax - xmin > 30.0);
  CHECK(ymin > 0.0);
  CHECK(ymax < 2.4);
}

TEST_CASE("hall: anchors at several heights, a truck at up to 2 m/s, lifting only while standing", "[sim][geometry]") {
  SiteScenarioConfig c = default_site_config(SiteKind::Hall);
  c.mount_rpy_deg.setZero();
  c.duration_s = 600.0;  // enough picks for some to be behind the truck
  SiteScenario sc(SiteKind::Hall, c);
  const auto anchors = sc.anchors();
  CHECK(anchors.size() >= 6);
  CHECK(anchors.size() <= 8);
  double amin = 1e9, amax = -1e9;
  for (const auto& a : anchors) {
    amin = std::min(amin, a.z());
    amax = std::max(amax, a.z());
  }
  CHECK(amax - amin > 1.0);
  CHECK(amin >= 2.0);
  CHECK(amax <= 8.0);
  CHECK(centred_singular_values(anchors)[2] > 0.5);  // not coplanar
  double vmax = 0.0, zmin = 1e9, zmax = -1e9;
  bool lifting_while_moving = false, reversing = false;
  each_state(sc, [&](double, const TruthState& s, const Kinematics& k) {
    const double vh = k.v.head<2>().norm();
    vmax = std::max(vmax, vh);
    zmin = std::min(zmin, s.p.z());
    zmax = std::max(zmax, s.p.z());
    if (std::abs(k.v.z()) > 1e-9 && vh > 1e-9) lifting_while_moving = true;
    if (vh > 0.5 && k.R.col(0).dot(k.v) < -0.99 * vh) reversing = true;
  });
  CHECK(vmax == Approx(2.0).epsilon(0.01));
  CHECK(zmax - zmin > 1.0);  // the mast
  CHECK_FALSE(lifting_while_moving);
  CHECK(reversing);
}
