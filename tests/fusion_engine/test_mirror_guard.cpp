// MirrorGuard on synthetic estimate trajectories against a ceiling at z = 3 (normal +z; a tag
// starting at z = 1 is on side -1). The rules (mirror_guard.h):
// - crossing: the estimate comes out on the other side carried by its own |v_n| > kMinSpeed and
//   > kSigmas sigma, towards that side -> side flips, no reflection; otherwise it is reflected;
// - bounce: enters the blind band towards the plane, leaves it on the same side away from it,
//   both at > kBounceSpeed and known (> kSigmas sigma), in < kMaxBandTime, with < kMaxSlowTime
//   slower than kBounceSpeed -> reflected and the side flips;
// - anything else in the band (a hover, a stop, an uncertain entry) -> no flip.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <vector>

#include "fusion/engine/mirror_guard.h"

using namespace uwbfuse::fusion;
using engine::MirrorGuard;
using multilateration::AnchorGeometry;

namespace {

const double kCeiling = 3.0;

AnchorGeometry ceiling() {
  const std::vector<Vec3> a{{0, 0, kCeiling}, {8, 0, kCeiling}, {8, 6, kCeiling}, {0, 6, kCeiling}};
  return AnchorGeometry::fit(a);
}

struct Tally {
  int reflects = 0, crossings = 0;
  std::vector<int> sides;  // side() after each check
};

// Where the estimate is fed: the plane's height it is mirrored through, whether it starts as the
// mirror image of the tag, and its horizontal place and speed.
struct Scene {
  double plane = kCeiling;
  bool mirrored = false;
  double x = 4.0, y = 3.0, vx = 0.3;
};

// Feeds the estimate z(t), vz(t) at 10 Hz over [0, t_end] with the given uncertainties. As the
// owner does, a reflect verdict puts the filter on the other side: from then on the estimate
// fed is the mirror image of z(t), vz(t) (and back on a second reflect).
Tally run(MirrorGuard& g, double t_end, const std::function<double(double)>& z,
          const std::function<double(double)>& vz, double sigma_s = 0.05, double sigma_vn = 0.02,
          const Scene& scene = {}) {
  Tally out;
  bool mirrored = scene.mirrored;
  for (int k = 0; k * 0.1 <= t_end + 1e-9; ++k) {
    const double t = k * 0.1;
    const double zk = mirrored ? 2.0 * scene.plane - z(t) : z(t);
    const double vk = mirrored ? -vz(t) : vz(t);
    const engine::MirrorVerdict v = g.check(t, Vec3(scene.x, scene.y, zk), Vec3(scene.vx, 0.0, vk),
                                            sigma_s * sigma_s, sigma_vn * sigma_vn);
    if (v.reflect) mirrored = !mirrored;
    out.reflects += v.reflect;
    out.crossings += v.crossed;
    out.sides.push_back(g.side());
  }
  return out;
}

}  // namespace

TEST_CASE("the guard starts on the tag's side and is active only for coplanar anchors", "[mirror_guard]") {
  MirrorGuard g;
  g.start(ceiling(), Vec3(4, 3, 1));
  CHECK(g.active());
  CHECK(g.side() == -1);
  g.start(ceiling(), Vec3(4, 3, 4));
  CHECK(g.side() == +1);

  const std::vector<Vec3> tet{{0, 0, 0}, {6, 0, 0}, {0, 6, 0}, {2, 2, 3}};
  MirrorGuard h;
  h.start(AnchorGeometry::fit(tet), Vec3(1, 1, 1));
  CHECK_FALSE(h.active());
  const engine::MirrorVerdict v = h.check(0.0, Vec3(1, 1, 5), Vec3(0, 0, -1), 0.01, 0.01);
  CHECK_FALSE(v.reflect);
  CHECK_FALSE(v.crossed);
}

TEST_CASE("a steady crossing of the plane flips the side once, without reflection", "[mirror_guard]") {
  MirrorGuard g;
  g.start(ceiling(), Vec3(4, 3, 1));
  // Up at 0.5 m/s from z = 1 to z = 5 (crosses at t = 4 s).
  const Tally r = run(g, 8.0, [](double t) { return 1.0 + 0.5 * t + 0.013; }, [](double) { return 0.5; });
  CHECK(r.crossings == 1);
  CHECK(r.reflects == 0);
  CHECK(r.sides[35] == -1);  // t = 3.5 s, z = 2.76: below
  CHECK(r.sides[45] == +1);  // t = 4.5 s, z = 3.26: above
  CHECK(g.side() == +1);

  // And back down through it.
  const Tally d = run(g, 8.0, [](double t) { return 5.0 - 0.5 * t + 0.013; }, [](double) { return -0.5; });
  CHECK(d.crossings == 1);
  CHECK(d.reflects == 0);
  CHECK(g.side() == -1);
}

TEST_CASE("an estimate sliding through the plane without vertical speed is put back", "[mirror_guard]") {
  MirrorGuard g;
  g.start(ceiling(), Vec3(4, 3, 2.9));
  // 3 cm/s < kMinSpeed: the estimate slid, the tag did not cross.
  const engine::MirrorVerdict v = g.check(0.0, Vec3(4, 3, 3.02), Vec3(0, 0, 0.03), 0.05 * 0.05, 1e-6);
  CHECK(v.reflect);
  CHECK_FALSE(v.crossed);
  CHECK(g.side() == -1);
  // Fast but not known (sigma 0.4 m/s: 0.5 < 2 x 0.4): also put back.
  const engine::MirrorVerdict u = g.check(0.1, Vec3(4, 3, 3.05), Vec3(0, 0, 0.5), 0.05 * 0.05, 0.4 * 0.4);
  CHECK(u.reflect);
  CHECK(g.side() == -1);
  // Moving away from the side it came from, but *towards* it (v_n < 0 while above): put back.
  const engine::MirrorVerdict w = g.check(0.2, Vec3(4, 3, 3.05), Vec3(0, 0, -0.5), 0.05 * 0.05, 1e-4);
  CHECK(w.reflect);
  CHECK(g.side() == -1);
}

TEST_CASE("an estimate that bounces off the plane at speed is put on the other side", "[mirror_guard]") {
  MirrorGuard g;
  g.start(ceiling(), Vec3(4, 3, 1));
  // The tag flies up through the ceiling at 0.5 m/s; the estimate bounces at 5 cm below it
  // (z = 2.95 at t = 4 s) and comes back down at 0.5 m/s: a V with a sharp turn.
  const auto z = [](double t) { return 2.95 - 0.5 * std::abs(t - 4.0); };
  const auto vz = [](double t) { return t < 4.0 ? 0.5 : -0.5; };
  const Tally r = run(g, 8.0, z, vz);
  // Band: kBand + 2 sigma_s = 0.35 m, entered at z = 2.65 (t = 3.4 s) and left at t = 4.6 s:
  // 1.2 s < kMaxBandTime, never slower than kBounceSpeed.
  CHECK(r.crossings == 1);
  CHECK(r.reflects == 1);
  CHECK(r.sides[39] == -1);
  CHECK(r.sides[50] == +1);
  CHECK(g.side() == +1);
}

TEST_CASE("a hover in the band is not a bounce", "[mirror_guard]") {
  MirrorGuard g;
  g.start(ceiling(), Vec3(4, 3, 1));
  // Up at 0.5 m/s to z = 2.85 (in the band), hover there 5 s (> kMaxBandTime), back down.
  const auto z = [](double t) {
    if (t < 3.7) return 1.0 + 0.5 * t;
    if (t < 8.7) return 2.85;
    return 2.85 - 0.5 * (t - 8.7);
  };
  const auto vz = [](double t) { return t < 3.7 ? 0.5 : (t < 8.7 ? 0.0 : -0.5); };
  const Tally r = run(g, 12.0, z, vz);
  CHECK(r.crossings == 0);
  CHECK(r.reflects == 0);
  for (const int s : r.sides) CHECK(s == -1);
}

TEST_CASE("a stop in the band, even a short visit, is not a bounce", "[mirror_guard]") {
  MirrorGuard g;
  g.start(ceiling(), Vec3(4, 3, 1));
  // In the band for 1.8 s (< kMaxBandTime) but 1.2 s of it standing (> kMaxSlowTime).
  const auto z = [](double t) {
    if (t < 3.6) return 1.0 + 0.5 * t;           // to 2.8 m
    if (t < 4.8) return 2.8;                     // stand 1.2 s
    return 2.8 - 0.5 * (t - 4.8);
  };
  const auto vz = [](double t) { return t < 3.6 ? 0.5 : (t < 4.8 ? 0.0 : -0.5); };
  const Tally r = run(g, 9.0, z, vz);
  CHECK(r.crossings == 0);
  CHECK(r.reflects == 0);
  CHECK(g.side() == -1);
}

TEST_CASE("a V with an uncertain entry speed is not a bounce", "[mirror_guard]") {
  MirrorGuard g;
  g.start(ceiling(), Vec3(4, 3, 1));
  // The same V as the bounce, but the vertical velocity's sigma is 0.3 m/s: 0.5 < 2 x 0.3.
  const auto z = [](double t) { return 2.95 - 0.5 * std::abs(t - 4.0); };
  const auto vz = [](double t) { return t < 4.0 ? 0.5 : -0.5; };
  const Tally r = run(g, 8.0, z, vz, 0.05, 0.3);
  CHECK(r.crossings == 0);
  CHECK(r.reflects == 0);
  CHECK(g.side() == -1);
}

TEST_CASE("a slow V (both speeds below kBounceSpeed) is not a bounce", "[mirror_guard]") {
  MirrorGuard g;
  g.start(ceiling(), Vec3(4, 3, 2.0));
  const auto z = [](double t) { return 2.95 - 0.1 * std::abs(t - 6.0); };
  const auto vz = [](double t) { return t < 6.0 ? 0.1 : -0.1; };
  const Tally r = run(g, 12.0, z, vz, 0.05, 0.01);
  CHECK(r.crossings == 0);
  CHECK(g.side() == -1);
}

namespace {

// A drone pad: four anchors at z = 0.6 m, the floor at z = 0.
const double kPlane = 0.6;
AnchorGeometry pad(double tilt = 0.0) {
  const std::vector<Vec3> a{{0, 0, kPlane}, {3, 0, kPlane + 3 * tilt}, {3, 3, kPlane + 3 * tilt}, {0, 3, kPlane}};
  return AnchorGeometry::fit(a);
}

// The estimate the track gives a drone that climbed through the plane with too little vertical
// speed to be judged: its mirror image, z_est = 2 * 0.6 - z_tag, hovering with sigma 0.15 m,
// uncertain vertical speed (0.3 m/s). Returns the tally over a climb from 1.0 m to 2.2 m.
Tally mirrored_climb(MirrorGuard& g, double sigma_s = 0.15) {
  return run(
      g, 6.0, [](double t) { return 1.0 + 0.2 * t; }, [](double) { return 0.2; }, sigma_s, 0.3,
      Scene{kPlane, true, 1.5, 1.5, 0.0});
}

}  // namespace

TEST_CASE("an estimate that went under the floor is put back above it, once", "[mirror_guard]") {
  MirrorGuard g;
  g.start(pad(), Vec3(1.5, 1.5, -0.1), 0.0);  // on the floor's side (-1), as the track was left
  const Tally r = mirrored_climb(g);
  // The mirror estimate 0.2 - 0.02 k first passes below -(kFloorMargin + kFloorSigmas x 0.15)
  // (-0.325 m: k = 27) and is put back at that step, not before.
  int first = 0;
  while (0.2 - 0.02 * first >= -(MirrorGuard::kFloorMargin + MirrorGuard::kFloorSigmas * 0.15)) ++first;
  REQUIRE(r.reflects == 1);
  CHECK(r.crossings == 1);
  REQUIRE(first >= 1);
  REQUIRE(first < static_cast<int>(r.sides.size()));
  CHECK(r.sides[first - 1] == -1);
  CHECK(r.sides[first] == +1);
  CHECK(g.side() == +1);  // above the plane, where the tag is; it stays there
}

TEST_CASE("the floor rule needs a floor, a level plane and an estimate clearly below the floor",
          "[mirror_guard]") {
  {  // No floor given (the owner found none below every anchor): the mirror stays.
    MirrorGuard g;
    g.start(pad(), Vec3(1.5, 1.5, -0.1));
    const Tally r = mirrored_climb(g);
    CHECK(r.reflects == 0);
    CHECK(g.side() == -1);
  }
  {  // An uncertain estimate (sigma 1 m: the bound is -1.6 m, never reached): no verdict.
    MirrorGuard g;
    g.start(pad(), Vec3(1.5, 1.5, -0.1), 0.0);
    const Tally r = mirrored_climb(g, 1.0);
    CHECK(r.reflects == 0);
  }
  {  // A drone standing on its pad whose estimate sits 0.3-0.5 m under the floor with the pad's
     // sigma 0.3 m (the bound is -0.55 m): a sound estimate, left where it is.
    MirrorGuard g;
    g.start(pad(), Vec3(1.5, 1.5, -0.3), 0.0);
    const Tally r = run(
        g, 4.0, [](double t) { return -0.4 + 0.1 * std::sin(3.0 * t); }, [](double t) { return 0.3 * std::cos(3.0 * t); },
        0.3, 0.3, Scene{kPlane, false, 1.5, 1.5, 0.0});
    CHECK(r.reflects == 0);
    CHECK(g.side() == -1);
  }
  {  // A tilted plane (|n_z| = 0.86 < kMinLevel): the mirror's height is not the rule's.
    MirrorGuard g;
    g.start(pad(0.6), Vec3(1.5, 1.5, -0.1), 0.0);
    REQUIRE(std::abs(g.geometry().normal.z()) < MirrorGuard::kMinLevel);
    const Tally r = mirrored_climb(g);
    CHECK(r.reflects == 0);
  }
}
