// ReferenceStopDetector: a tag's truth track with known stops (still, with mocap-like jitter), a
// pause too short to count, and a track that ends on a stop.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "fusion/survey/reference_stops.h"

using uwbfuse::fusion::Vec3;
using namespace uwbfuse::fusion::survey;

TEST_CASE("stops of 5 s or more are found with their times and mean point; shorter pauses are not", "[reference_stops]") {
  ReferenceStopDetector d;
  std::vector<ReferenceStop> stops;
  auto feed = [&](double t, const Vec3& p) {
    if (auto s = d.add(t, p)) stops.push_back(*s);
  };
  double t = 0.0;
  const double dt = 0.01;  // 100 Hz truth
  // 8 s on P1 with 2 mm of jitter (within the 1 cm radius).
  for (; t < 8.0 - 1e-9; t += dt) feed(t, Vec3(1.0, 2.0, 0.3) + 0.002 * Vec3(std::sin(37 * t), std::cos(53 * t), 0));
  // 3 s walking at 0.5 m/s to P2.
  for (double u = 0; u < 3.0 - 1e-9; u += dt, t += dt) feed(t, Vec3(1.0 + 0.5 * u, 2.0, 0.3));
  // 3 s on P2: too short.
  for (double u = 0; u < 3.0 - 1e-9; u += dt, t += dt) feed(t, Vec3(2.5, 2.0, 0.3));
  // Walking on, then 6 s on P3 where the track ends.
  for (double u = 0; u < 2.0 - 1e-9; u += dt, t += dt) feed(t, Vec3(2.5, 2.0 + 0.5 * u, 0.3));
  const double p3_start = t;
  for (double u = 0; u < 6.0 - 1e-9; u += dt, t += dt) feed(t, Vec3(2.5, 3.0, 0.3));
  if (auto s = d.finish()) stops.push_back(*s);

  REQUIRE(stops.size() == 2);
  CHECK(stops[0].t0 == Approx(0.0));
  CHECK(stops[0].t1 == Approx(8.0).margin(0.02));  // the first walking sample is still within 1 cm
  CHECK((stops[0].p - Vec3(1.0, 2.0, 0.3)).norm() < 0.001);  // the jitter averages out
  CHECK(stops[1].t0 == Approx(p3_start).margin(0.02));
  CHECK(stops[1].t1 == Approx(t - dt).margin(1e-6));
  CHECK((stops[1].p - Vec3(2.5, 3.0, 0.3)).norm() < 1e-4);  // the last centimetre of the approach is in it
  CHECK(stops[1].samples > 590);
}

TEST_CASE("a track always moving has no stops", "[reference_stops]") {
  ReferenceStopDetector d;
  int found = 0;
  for (double t = 0; t < 60; t += 0.1) found += d.add(t, Vec3(0.2 * t, 0, 0)).has_value();  // 2 cm per sample
  found += d.finish().has_value();
  CHECK(found == 0);
}
