// The range-only (no IMU) filter on simulated tracks with known truth: it keeps to the mirror side
// it started on (or the configured one), it rides out a burst of outlier ranges and comes back,
// it survives a jump of the tag, and with clustered anchors and the tag 10 m away (the Hanyang
// geometry) it degrades gracefully instead of diverging. Ranges arrive one anchor at a time.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "fusion/rangeonly/range_only_filter.h"
#include "fusion/engine/tag_engine.h"
#include "fusion/rangeonly/range_cycle.h"
#include "fusion/sim/random.h"

using namespace uwbfuse::fusion;

namespace {

// A tag driving a circle of radius r (m) around c at speed v (m/s), at height c.z().
Vec3 circle(const Vec3& c, double r, double v, double t) {
  const double w = v / r;
  return c + Vec3(r * std::cos(w * t), r * std::sin(w * t), 0.0);
}

struct Track {
  double rms_xy = 0.0;  // m, over the scored part
  double max_xy = 0.0;  // m
  int n = 0;
  bool finite = true;
};

// Runs the tight filter directly: ranges at 40 Hz in turn to each anchor, Gaussian noise sigma.
// `bias(t)` is added to every range (an outlier burst). Scored after `skip` s.
template <class Truth, class Bias, class Check>
Track run_filter(rangeonly::RangeOnlyFilter& f, const std::vector<Vec3>& anchors, Truth truth,
                 Bias bias, double seconds, double skip, Check check, std::uint64_t seed = 7) {
  sim::Rng rng(seed);
  Track tr;
  double se = 0.0;
  const int na = static_cast<int>(anchors.size());
  for (int k = 1; k < static_cast<int>(seconds * 40); ++k) {
    const double t = k / 40.0;
    const Vec3 p = truth(t);
    const Vec3& a = anchors[k % na];
    f.predict(t);
    f.update_range(a, k % na, (p - a).norm() + 0.05 * rng.normal() + bias(t), 0.05);
    const double e = (f.position() - p).head<2>().norm();
    tr.finite = tr.finite && f.position().allFinite() && f.position_cov().allFinite();
    check(t, f);
    if (t < skip) continue;
    se += e * e;
    tr.max_xy = std::max(tr.max_xy, e);
    ++tr.n;
  }
  tr.rms_xy = std::sqrt(se / std::max(tr.n, 1));
  return tr;
}

// Four anchors on a wall (the plane x = 0): the tag in front of it and its mirror image behind it
// have the same ranges.
const std::vector<Vec3> kWall = {{0, 0, 0.5}, {0, 4, 0.5}, {0, 0, 2.5}, {0, 4, 2.3}};

}  // namespace

TEST_CASE("anchor plane: coplanar anchors give a plane, spread anchors none") {
  const rangeonly::AnchorPlane wall = rangeonly::AnchorPlane::fit(kWall.data(), 4);
  REQUIRE(wall.valid);
  CHECK(std::abs(std::abs(wall.normal.x()) - 1.0) < 1e-9);
  CHECK(wall.normal.x() > 0.0);  // a vertical plane is oriented +x
  const std::vector<Vec3> ceiling = {{0, 0, 3}, {5, 0, 3}, {0, 5, 3}, {5, 5, 3}};
  const rangeonly::AnchorPlane c = rangeonly::AnchorPlane::fit(ceiling.data(), 4);
  REQUIRE(c.valid);
  CHECK(c.normal.z() == Approx(1.0));
  CHECK(c.signed_distance(Vec3(1, 1, 1)) == Approx(-2.0));
  const std::vector<Vec3> spread = {{0, 0, 0}, {5, 0, 0}, {0, 5, 0}, {0, 0, 3}};
  CHECK_FALSE(rangeonly::AnchorPlane::fit(spread.data(), 4).valid);
}

TEST_CASE("range-only filter keeps the mirror side it started on, and a configured side") {
  const rangeonly::AnchorPlane wall = rangeonly::AnchorPlane::fit(kWall.data(), 4);
  const Vec3 centre(0.6, 2.0, 1.2);  // the circle passes 0.1 m in front of the wall
  auto truth = [&](double t) { return circle(centre, 0.5, 0.5, t); };
  ekf::ConstantVelocityConfig cfg;
  Mat3 cov = Mat3::Identity() * 0.25;  // a wide start: the updates alone could cross the wall

  SECTION("the side of the first fix") {
    rangeonly::RangeOnlyFilter f;
    f.initialise(0.0, truth(0.0) + Vec3(0.3, 0.2, 0.0), cov, cfg, wall);
    double min_x = 1e9;
    const Track tr = run_filter(f, kWall, truth, [](double) { return 0.0; }, 30.0, 5.0,
                                [&](double, const rangeonly::RangeOnlyFilter& g) { min_x = std::min(min_x, g.position().x()); });
    CHECK(tr.finite);
    CHECK(min_x >= 0.0);  // never behind the wall
    // Near the wall the ranges hardly see x (d rho / dx = x / rho -> 0): x rides on the motion
    // model there, so the error across the wall (~0.1 m) is 4x the one along it (~0.03 m).
    CHECK(tr.rms_xy < 0.15);
  }
  SECTION("a configured side wins over the first fix") {
    cfg.plane_side = -1;  // the tag is known to be behind the wall (x < 0)
    rangeonly::RangeOnlyFilter f;
    f.initialise(0.0, truth(0.0), cov, cfg, wall);
    double max_x = -1e9;
    auto mirror = [&](double t) { Vec3 p = truth(t); p.x() = -p.x(); return p; };
    const Track tr = run_filter(f, kWall, mirror, [](double) { return 0.0; }, 30.0, 5.0,
                                [&](double, const rangeonly::RangeOnlyFilter& g) { max_x = std::max(max_x, g.position().x()); });
    CHECK(max_x <= 0.0);
    CHECK(tr.rms_xy < 0.15);
  }
}

TEST_CASE("range-only filter rides out a burst of outlier ranges and recovers") {
  const std::vector<Vec3> room = {{0, 0, 2.5}, {6, 0, 2.5}, {0, 6, 2.5}, {6, 6, 1.0}};
  auto truth = [](double t) { return circle(Vec3(3, 3, 1.0), 2.0, 1.0, t); };
  // Without a burst the worst error of this track is ~0.15 m (5 cm ranges, 0.5 m/s^2 centripetal).
  auto run = [&](auto burst, double from, double to, double& worst_during, double& worst_after) {
    rangeonly::RangeOnlyFilter f;
    f.initialise(0.0, truth(0.0), Mat3::Identity() * 0.01, ekf::ConstantVelocityConfig{}, rangeonly::AnchorPlane{});
    worst_during = worst_after = 0.0;
    int k = 0;
    const Track tr = run_filter(f, room, truth, [&](double t) { return burst(t, ++k); }, 20.0, 0.0,
                                [&](double t, const rangeonly::RangeOnlyFilter& g) {
      const double e = (g.position() - truth(t)).head<2>().norm();
      if (t >= from && t < to) worst_during = std::max(worst_during, e);
      if (t >= to + 2.0) worst_after = std::max(worst_after, e);
    });
    CHECK(tr.finite);
    return f.resets();
  };
  SECTION("one anchor 3 m long for 2 s (multipath): its ranges are gated out, the track kept") {
    double during, after;
    const int resets = run([](double t, int k) { return t >= 10.0 && t < 12.0 && k % 4 == 1 ? 3.0 : 0.0; }, 10.0, 12.0,
                           during, after);
    CHECK(resets == 0);  // a quarter of the ranges rejected: no reopening
    CHECK(during < 0.25);
    CHECK(after < 0.25);
  }
  SECTION("every range 3 m long for 1 s: the filter coasts and comes back") {
    double during, after;
    const int resets = run([](double t, int) { return t >= 10.0 && t < 11.0 ? 3.0 : 0.0; }, 10.0, 11.0, during, after);
    CHECK(resets > 0);  // the recovery policy ran
    // Coasting straight for 1 s on a 2 m circle at 1 m/s: a t^2 / 2 = 0.25 m, plus the track error.
    CHECK(during < 0.6);  // not pulled 3 m off
    CHECK(after < 0.25);  // back on track within 2 s of the burst's end
  }
}

TEST_CASE("engine, range-only: one anchor per epoch, a 5 m jump of the tag is recovered from") {
  const std::vector<Vec3> room = {{0, 0, 2.5}, {6, 0, 2.5}, {0, 6, 2.5}, {6, 6, 1.0}};
  TagConfig cfg;
  cfg.use_imu = false;
  TagEngine engine(room, cfg);
  sim::Rng rng(3);
  int uwb = 0, fused = 0;
  double worst_late = 0.0;
  for (int k = 0; k < 40 * 30; ++k) {
    const double t = k / 40.0;
    const Vec3 p = t < 15.0 ? Vec3(1.5, 1.5, 1.0) : Vec3(4.5, 5.5, 1.0);  // teleported at 15 s
    RangeEpoch e;
    e.t = t;
    e.n = 1;
    e.ranges[0] = Range{k % 4, (p - room[k % 4]).norm() + 0.05 * rng.normal()};
    const FixBatch b = engine.add_ranges(e);
    for (int i = 0; i < b.n; ++i) {
      if (b.fixes[i].source == FixSource::Uwb) {
        ++uwb;
        continue;
      }
      ++fused;
      REQUIRE(b.fixes[i].p.allFinite());
      if (t > 20.0) worst_late = std::max(worst_late, (b.fixes[i].p - p).head<2>().norm());
    }
  }
  CHECK(uwb >= 290);      // one UWB-only fix per 4-range cycle (300 cycles)
  CHECK(fused >= 1150);   // a fused fix per range once started
  CHECK(worst_late < 0.15);
  CHECK(engine.counters().uwb_failures == 0);
}

TEST_CASE("engine, range-only: clustered anchors and the tag 10 m away degrade gracefully") {
  // The Hanyang Case_1 anchors: a 1.9 m x 1.7 m box, heights 0.5 and 1.97 m.
  const std::vector<Vec3> cluster = {{0.69, 0.87, 0.5}, {2.5775, 0.87, 1.97}, {2.5775, -0.87, 1.97}, {2.5775, -0.87, 0.5}};
  TagConfig cfg;
  cfg.use_imu = false;
  TagEngine engine(cluster, cfg);
  sim::Rng rng(11);
  // Walks out from 4 m to 10 m from the cluster and round an arc, 1.2 m/s, at 1.0 m height.
  auto truth = [](double t) {
    const double r = std::min(4.0 + 0.6 * t, 10.0), a = -2.0 + 0.05 * t;
    return Vec3(1.6 + r * std::cos(a), r * std::sin(a), 1.0);
  };
  double se = 0.0, se_uwb = 0.0, worst = 0.0;
  int n = 0, n_uwb = 0;
  for (int k = 0; k < 40 * 60; ++k) {
    const double t = k / 40.0;
    const Vec3 p = truth(t);
    const Vec3& a = cluster[k % 4];
    RangeEpoch e;
    e.t = t;
    e.n = 1;
    // 7 cm range noise (the recording's spread), and one range in 50 a gross outlier.
    const double outlier = rng.uniform() < 0.02 ? 2.0 + 3.0 * rng.uniform() : 0.0;
    e.ranges[0] = Range{k % 4, (p - a).norm() + 0.07 * rng.normal() + outlier};
    const FixBatch b = engine.add_ranges(e);
    for (int i = 0; i < b.n; ++i) {
      const Fix& f = b.fixes[i];
      REQUIRE(f.p.allFinite());
      REQUIRE(f.cov.allFinite());
      const double err = (f.p - truth(f.t)).head<2>().norm();
      if (t < 5.0) continue;
      if (f.source == FixSource::Uwb) {
        se_uwb += err * err;
        ++n_uwb;
      } else {
        se += err * err;
        worst = std::max(worst, err);
        ++n;
      }
    }
  }
  const double rms = std::sqrt(se / n), rms_uwb = std::sqrt(se_uwb / std::max(n_uwb, 1));
  INFO("fused 2D RMSE " << rms << " m (n " << n << "), max " << worst << " m; UWB-only RMSE " << rms_uwb << " m (n " << n_uwb << ")");
  CHECK(n > 2000);
  CHECK(rms < 0.5);
  CHECK(worst < 2.0);
  CHECK(rms < rms_uwb);  // the motion model beats the per-cycle solution on this geometry
}

TEST_CASE("range cycle: single-anchor epochs are regrouped, closing on completion, repeat or span") {
  const std::vector<Vec3> anchors = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  rangeonly::RangeCycle cycle(0.2);
  multilateration::Problem pr;
  double t = -1.0;
  auto one = [](double tt, int a, double d) {
    RangeEpoch e;
    e.t = tt;
    e.n = 1;
    e.ranges[0] = Range{a, d};
    return e;
  };
  CHECK_FALSE(cycle.add(one(0.00, 0, 1.0), anchors, pr, t));
  CHECK_FALSE(cycle.add(one(0.01, 1, 2.0), anchors, pr, t));
  REQUIRE(cycle.add(one(0.02, 2, 3.0), anchors, pr, t));  // complete
  CHECK(pr.n == 3);
  CHECK(t == 0.02);
  CHECK(pr.d[2] == 3.0);
  CHECK(pr.anchor[1] == anchors[1]);
  CHECK_FALSE(cycle.add(one(0.10, 0, 1.0), anchors, pr, t));
  REQUIRE(cycle.add(one(0.11, 0, 1.1), anchors, pr, t));  // anchor 0 repeats: the cycle closes
  CHECK(pr.n == 1);
  CHECK(t == 0.10);
  REQUIRE(cycle.add(one(0.50, 1, 2.0), anchors, pr, t));  // more than 0.2 s after the first
  CHECK(pr.n == 1);
  CHECK(t == 0.11);
}
