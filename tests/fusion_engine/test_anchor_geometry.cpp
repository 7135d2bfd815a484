// AnchorGeometry::fit against closed forms: a ceiling is a plane with normal +z and no
// thickness; a tetrahedron is no plane; anchors on an inclined line get the plane through the
// line that is closest to horizontal, whose normal leans from the vertical by exactly the line's
// elevation; lateral() is the unit tangent of the circle about the line and the distance to it.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <vector>

#include "fusion/multilateration/anchor_geometry.h"
#include "fusion/sim/random.h"

using namespace uwbfuse::fusion;
using multilateration::AnchorGeometry;

TEST_CASE("ceiling anchors are coplanar with normal +z and no thickness", "[anchor_geometry]") {
  const std::vector<Vec3> a{{0, 0, 3}, {8, 0, 3}, {8, 6, 3}, {0, 6, 3}};
  const AnchorGeometry g = AnchorGeometry::fit(a);
  CHECK(g.n == 4);
  CHECK(g.coplanar);
  CHECK_FALSE(g.collinear);  // an 8 x 6 rectangle: width / extent = 3 / 4
  CHECK(g.thickness == Approx(0.0).margin(1e-9));
  // Oriented +z (header: "oriented +z").
  CHECK(g.normal.z() == Approx(1.0).margin(1e-12));
  CHECK((g.centroid - Vec3(4, 3, 3)).norm() == Approx(0.0).margin(1e-12));
  // RMS spreads of a rectangle's corners about its centre: half the side lengths.
  CHECK(g.extent == Approx(4.0).epsilon(1e-9));
  CHECK(g.width == Approx(3.0).epsilon(1e-9));
  CHECK(std::abs(g.axis.x()) == Approx(1.0).margin(1e-9));
  // A tag 2 m below the ceiling and its mirror 2 m above it.
  CHECK(g.signed_distance(Vec3(1, 2, 1)) == Approx(-2.0).margin(1e-12));
  CHECK((g.mirror(Vec3(1, 2, 1)) - Vec3(1, 2, 5)).norm() == Approx(0.0).margin(1e-12));
}

TEST_CASE("anchors flipped upside down still get a +z normal", "[anchor_geometry]") {
  // Same ceiling given in an order whose scatter eigenvector may come out as -z.
  const std::vector<Vec3> a{{0, 6, 2.5}, {0, 0, 2.5}, {8, 6, 2.5}, {8, 0, 2.5}, {4, 3, 2.5}};
  const AnchorGeometry g = AnchorGeometry::fit(a);
  CHECK(g.coplanar);
  CHECK(g.normal.z() == Approx(1.0).margin(1e-12));
}

TEST_CASE("a slightly uneven ceiling stays coplanar, a tetrahedron does not", "[anchor_geometry]") {
  // +-5 cm heights: RMS distance from the best plane <= 5 cm < 0.15 m.
  const std::vector<Vec3> uneven{{0, 0, 3.05}, {8, 0, 2.95}, {8, 6, 3.05}, {0, 6, 2.95}};
  const AnchorGeometry gu = AnchorGeometry::fit(uneven);
  CHECK(gu.coplanar);
  CHECK(gu.thickness <= 0.05 + 1e-9);
  CHECK(gu.thickness > 0.0);

  // Regular tetrahedron of edge L: the vertices are (+-1,+-1,+-1) with an even number of minus
  // signs, scaled; the scatter is isotropic with variance s^2 per axis (s = half cube side), so
  // thickness = width = extent = s.
  const double s = 2.0;
  const std::vector<Vec3> tet{{s, s, s}, {s, -s, -s}, {-s, s, -s}, {-s, -s, s}};
  const AnchorGeometry gt = AnchorGeometry::fit(tet);
  CHECK_FALSE(gt.coplanar);
  CHECK_FALSE(gt.collinear);
  CHECK(gt.thickness == Approx(s).epsilon(1e-9));

  // An ordinary site: three on the ceiling, one on the floor.
  const std::vector<Vec3> site{{0, 0, 2.8}, {10, 0, 2.8}, {10, 8, 2.8}, {0, 8, 0.3}};
  const AnchorGeometry gs = AnchorGeometry::fit(site);
  CHECK_FALSE(gs.coplanar);
  CHECK(gs.thickness > AnchorGeometry::kCoplanarThickness);
}

TEST_CASE("a vertical wall of anchors has the normal +x", "[anchor_geometry]") {
  const std::vector<Vec3> wall{{2, 0, 0.5}, {2, 6, 0.5}, {2, 6, 2.5}, {2, 0, 2.5}};
  const AnchorGeometry g = AnchorGeometry::fit(wall);
  CHECK(g.coplanar);
  CHECK(g.normal.x() == Approx(1.0).margin(1e-9));
}

TEST_CASE("anchors on an inclined line: collinear, plane through the line closest to horizontal", "[anchor_geometry]") {
  // A line with azimuth psi and elevation phi; the plane through it that is closest to
  // horizontal has the normal n = (z - (z.a) a) / |...|, so angle(n, z) = phi exactly.
  sim::Rng rng(7);
  for (const double phi_deg : {0.0, 10.0, 25.0, 40.0}) {
    const double phi = phi_deg * std::numbers::pi / 180.0;
    const double psi = 0.6;
    const Vec3 dir(std::cos(psi) * std::cos(phi), std::sin(psi) * std::cos(phi), std::sin(phi));
    const Vec3 origin(1.0, 2.0, 2.7);
    std::vector<Vec3> a;
    for (int k = 0; k < 7; ++k) {
      const Vec3 noise(rng.normal(), rng.normal(), rng.normal());
      a.push_back(origin + 5.0 * k * dir + 0.01 * noise);  // 30 m line, 1 cm mounting noise
    }
    const AnchorGeometry g = AnchorGeometry::fit(a);
    INFO("elevation " << phi_deg << " deg");
    CHECK(g.collinear);
    CHECK(g.coplanar);  // not vertical: the plane is defined
    // The axis is the line (1 cm over a 20 m RMS extent: < 1e-3 rad).
    CHECK(std::abs(g.axis.dot(dir)) > std::cos(2e-3));
    // The plane contains the line...
    CHECK(std::abs(g.normal.dot(dir)) < 2e-3);
    for (const Vec3& p : a) CHECK(std::abs(g.signed_distance(p)) < 0.05);
    // ... and is the one closest to horizontal: its normal leans by the elevation.
    CHECK(std::acos(std::min(1.0, g.normal.z())) == Approx(phi).margin(2e-3));
    CHECK(g.normal.z() > 0.0);  // the floor side keeps its meaning: +z up
  }
}

TEST_CASE("a vertical line of anchors has no plane", "[anchor_geometry]") {
  const std::vector<Vec3> mast{{3, 3, 0.5}, {3, 3, 1.5}, {3, 3, 2.5}, {3.01, 3, 3.5}};
  const AnchorGeometry g = AnchorGeometry::fit(mast);
  CHECK(g.collinear);
  CHECK_FALSE(g.coplanar);
}

TEST_CASE("two anchors are collinear", "[anchor_geometry]") {
  const std::vector<Vec3> two{{0, 0, 2.7}, {10, 0, 2.7}};
  const AnchorGeometry g = AnchorGeometry::fit(two);
  CHECK(g.collinear);
  CHECK(std::abs(g.normal.z()) == Approx(1.0).margin(1e-12));
}

TEST_CASE("lateral: the direction about the line and the distance from it", "[anchor_geometry]") {
  // Corridor: anchors along x at y = 1.2, z = 2.7.
  const std::vector<Vec3> line{{0, 1.2, 2.7}, {6, 1.2, 2.7}, {12, 1.2, 2.7}, {18, 1.2, 2.7}};
  const AnchorGeometry g = AnchorGeometry::fit(line);
  REQUIRE(g.collinear);

  const Vec3 p(7.0, 1.7, 1.2);          // 0.5 m across, 1.5 m below the line
  const Vec3 r(0.0, 0.5, -1.5);         // p minus its foot on the line
  double radius = -1.0;
  const Vec3 u = g.lateral(p, radius);
  CHECK(radius == Approx(std::sqrt(0.25 + 2.25)).epsilon(1e-9));
  CHECK(u.norm() == Approx(1.0).epsilon(1e-9));
  CHECK(std::abs(u.dot(g.axis)) < 1e-9);  // about the line: perpendicular to it...
  CHECK(std::abs(u.dot(r)) < 1e-9);       // ... and to the radius: the circle's tangent
  // Moving p a little along u keeps its distance from the line (to first order).
  double radius2 = 0.0;
  g.lateral(p + 1e-4 * u, radius2);
  CHECK(radius2 == Approx(radius).epsilon(1e-7));

  // On the line: zero direction and radius.
  double r0 = -1.0;
  CHECK(g.lateral(Vec3(5, 1.2, 2.7), r0).norm() == 0.0);
  CHECK(r0 == Approx(0.0).margin(1e-9));

  // Anchors not collinear: zero direction, zero radius.
  const std::vector<Vec3> room{{0, 0, 3}, {8, 0, 3}, {8, 6, 3}, {0, 6, 3}};
  const AnchorGeometry gr = AnchorGeometry::fit(room);
  double rr = -1.0;
  CHECK(gr.lateral(p, rr).norm() == 0.0);
  CHECK(rr == 0.0);
}
