// The zones' pure parts against hand-computed answers: point in polygon (convex, concave, on an
// edge or vertex), the outline checks a PUT is validated with, height bounds, and the dwell state
// machine (flicker shorter than the dwell, a clean pass, degraded fixes being the caller's
// business, replacement of the set).
#include <catch2/catch.hpp>

#include "server/zones/zone.h"
#include "server/zones/zone_tracker.h"

using namespace uwbfuse::zones;

namespace {

Polygon square(double x0, double y0, double x1, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }

// An L (concave at (1, 1)): the unit squares [0,2]x[0,1] and [0,1]x[1,2].
const Polygon kL = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};

Zone zone(std::string id, Polygon p) { return {std::move(id), "zone", std::move(p), std::nullopt, std::nullopt}; }

}  // namespace

TEST_CASE("point in polygon: inside, outside, the outline counts as inside", "[zones.geometry]") {
  const Polygon sq = square(0, 0, 1, 1);
  CHECK(point_in_polygon(sq, {0.5, 0.5}));
  CHECK_FALSE(point_in_polygon(sq, {1.5, 0.5}));
  CHECK_FALSE(point_in_polygon(sq, {-0.001, 0.5}));
  CHECK(point_in_polygon(sq, {1.0, 0.5}));  // on the right edge
  CHECK(point_in_polygon(sq, {0.5, 0.0}));  // on the bottom edge
  CHECK(point_in_polygon(sq, {1.0, 1.0}));  // a vertex
  CHECK_FALSE(point_in_polygon(sq, {2.0, 0.0}));  // on the bottom edge's line, beyond it
  // Clockwise order gives the same answers.
  const Polygon cw(sq.rbegin(), sq.rend());
  CHECK(point_in_polygon(cw, {0.5, 0.5}));
  CHECK_FALSE(point_in_polygon(cw, {1.5, 0.5}));
}

TEST_CASE("point in polygon: a concave L", "[zones.geometry]") {
  CHECK(point_in_polygon(kL, {1.5, 0.5}));
  CHECK(point_in_polygon(kL, {0.5, 1.5}));
  CHECK_FALSE(point_in_polygon(kL, {1.5, 1.5}));  // the notch
  CHECK(point_in_polygon(kL, {1.5, 1.0}));        // on the notch's lower edge
  CHECK(point_in_polygon(kL, {1.0, 1.5}));        // on the notch's left edge
  // A horizontal ray from (0.5, 1) runs along the edge (2,1)-(1,1) and through the vertex (1,1):
  // still one crossing.
  CHECK(point_in_polygon(kL, {0.5, 1.0}));
  CHECK_FALSE(point_in_polygon(kL, {-0.5, 1.0}));
  CHECK_FALSE(point_in_polygon(kL, {2.5, 1.0}));
}

TEST_CASE("point in polygon: a triangle and a ray through a vertex", "[zones.geometry]") {
  const Polygon tri = {{0, 0}, {4, 0}, {2, 2}};
  CHECK(point_in_polygon(tri, {2, 1}));
  CHECK(point_in_polygon(tri, {1, 1}));            // on the left edge y = x
  CHECK_FALSE(point_in_polygon(tri, {1, 1.01}));
  CHECK_FALSE(point_in_polygon(tri, {0, 2}));      // level with the apex, left of it
  CHECK_FALSE(point_in_polygon(tri, {3, 2}));      // level with the apex, right of it
  CHECK(point_in_polygon(tri, {2, 2}));            // the apex
}

TEST_CASE("bounds: the box around a concave outline, edges included", "[zones.geometry]") {
  const Bounds b = bounds_of(kL);
  CHECK(b.min_x == 0.0);
  CHECK(b.max_x == 2.0);
  CHECK(b.min_y == 0.0);
  CHECK(b.max_y == 2.0);
  CHECK(b.contains({2.0, 2.0}));
  CHECK(b.contains({1.5, 1.5}));          // in the box, not in the L: the polygon test decides
  CHECK_FALSE(point_in_polygon(kL, {1.5, 1.5}));
  CHECK_FALSE(b.contains({2.0001, 1.0}));
}

TEST_CASE("outline checks: what a zone's polygon may not be", "[zones.geometry]") {
  CHECK_FALSE(outline_problem(square(0, 0, 1, 1)));
  CHECK_FALSE(outline_problem(kL));
  CHECK_FALSE(outline_problem({{0, 0}, {1, 0}, {2, 0}, {1, 1}}));  // a collinear vertex on an edge is fine

  const auto two = outline_problem({{0, 0}, {1, 0}});
  REQUIRE(two);
  CHECK_THAT(two->message, Catch::Contains("at least 3 points"));

  // A bow tie: edges 0 (0,0)-(1,1) and 2 (1,0)-(0,1) cross at (0.5, 0.5).
  const auto bow = outline_problem({{0, 0}, {1, 1}, {1, 0}, {0, 1}});
  REQUIRE(bow);
  CHECK_THAT(bow->message, Catch::Contains("edges 0 and 2 cross"));

  // Vertex (2, 0) lies on edge 0 (0,0)-(4,0): edges 0 and 2 touch there.
  const auto touch = outline_problem({{0, 0}, {4, 0}, {4, 2}, {2, 0}, {0, 2}});
  REQUIRE(touch);
  CHECK_THAT(touch->message, Catch::Contains("edges 0 and 2 cross or touch"));

  const auto repeat = outline_problem({{0, 0}, {1, 0}, {1, 0}, {0, 1}});
  REQUIRE(repeat);
  CHECK(repeat->vertex == std::optional<std::size_t>(2));

  // A spike: (0,0) (2,0) (1,0) ... folds edge 1 back onto edge 0.
  const auto spike = outline_problem({{0, 0}, {2, 0}, {1, 0}, {0, 1}});
  REQUIRE(spike);
  CHECK_THAT(spike->message, Catch::Contains("fold back"));

  const auto flat = outline_problem({{0, 0}, {1, 1}, {2, 2}});
  REQUIRE(flat);
}

TEST_CASE("height bounds are inclusive; unset bounds do not limit", "[zones.geometry]") {
  Zone z = zone("z", square(0, 0, 1, 1));
  CHECK(contains(z, 0.5, 0.5, -100));
  z.z_min = 0.0;
  z.z_max = 2.0;
  CHECK(contains(z, 0.5, 0.5, 0.0));
  CHECK(contains(z, 0.5, 0.5, 2.0));
  CHECK_FALSE(contains(z, 0.5, 0.5, 2.01));
  CHECK_FALSE(contains(z, 0.5, 0.5, -0.01));
  CHECK_FALSE(contains(z, 1.5, 0.5, 1.0));
}

namespace {

// Fixes of tag T0 at 10 Hz along x, y = 0.5 (the zone is [0,1] x [0,1]); returns the events.
std::vector<ZoneEvent> walk(ZoneTracker& tr, const std::vector<double>& xs, double t0 = 0.0) {
  std::vector<ZoneEvent> out;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const double t = t0 + 0.1 * static_cast<double>(i);
    tr.on_fix(1, "T0", xs[i], 0.5, 0.0, t, 1000 + static_cast<std::int64_t>(i) * 100, out);
  }
  return out;
}

ZoneTracker tracker_with_square(double dwell_s) {
  ZoneTracker tr;
  std::vector<ZoneEvent> none;
  tr.set_zones({dwell_s, {zone("dock", square(0, 0, 1, 1))}}, 0, none);
  REQUIRE(none.empty());
  return tr;
}

}  // namespace

TEST_CASE("dwell: a clean pass gives exactly one enter and one exit, dwell_s after each crossing", "[zones.tracker]") {
  ZoneTracker tr = tracker_with_square(1.0);
  std::vector<double> xs;
  for (int i = 0; i < 20; ++i) xs.push_back(-1.0);  // t 0.0 .. 1.9 outside
  for (int i = 0; i < 30; ++i) xs.push_back(0.5);   // t 2.0 .. 4.9 inside
  for (int i = 0; i < 20; ++i) xs.push_back(2.0);   // t 5.0 .. 6.9 outside
  const auto ev = walk(tr, xs);
  REQUIRE(ev.size() == 2);
  CHECK(ev[0].enter);
  CHECK(ev[0].zone == "dock");
  CHECK(ev[0].tag == "T0");
  CHECK(ev[0].t == Approx(3.0));                    // first inside at 2.0, + 1 s
  CHECK(ev[0].ts == 1000 + 30 * 100);               // that fix's ts
  CHECK_FALSE(ev[1].enter);
  CHECK(ev[1].t == Approx(6.0));
  CHECK(tr.occupants() == std::vector<std::vector<std::string>>{{}});
}

TEST_CASE("dwell: a flicker shorter than the dwell makes no event", "[zones.tracker]") {
  ZoneTracker tr = tracker_with_square(1.0);
  std::vector<double> xs;
  // 0.9 s inside (9 fixes), out, 0.9 s inside again, out: never 1 s on the inside.
  for (int round = 0; round < 3; ++round) {
    for (int i = 0; i < 5; ++i) xs.push_back(-0.5);
    for (int i = 0; i < 9; ++i) xs.push_back(0.5);
  }
  for (int i = 0; i < 5; ++i) xs.push_back(-0.5);
  CHECK(walk(tr, xs).empty());
  CHECK(tr.occupants() == std::vector<std::vector<std::string>>{{}});

  // Inside for good, with one fix outside within the dwell: the wait restarts after it.
  ZoneTracker tr2 = tracker_with_square(1.0);
  std::vector<double> ys(5, 0.5);
  ys.push_back(-0.5);                // t 0.5: back out, cancels
  for (int i = 0; i < 15; ++i) ys.push_back(0.5);  // t 0.6 ..
  const auto ev = walk(tr2, ys);
  REQUIRE(ev.size() == 1);
  CHECK(ev[0].t == Approx(1.6));
  CHECK(tr2.occupants() == std::vector<std::vector<std::string>>{{"T0"}});
}

TEST_CASE("dwell 0 switches on the first fix; a boundary fix counts as inside", "[zones.tracker]") {
  ZoneTracker tr = tracker_with_square(0.0);
  const auto ev = walk(tr, {-0.5, 1.0, 1.0, 1.5});
  REQUIRE(ev.size() == 2);
  CHECK(ev[0].enter);
  CHECK(ev[0].t == Approx(0.1));
  CHECK_FALSE(ev[1].enter);
  CHECK(ev[1].t == Approx(0.3));
}

TEST_CASE("height bounds: a tag under the zone's floor is not in it", "[zones.tracker]") {
  ZoneTracker tr;
  std::vector<ZoneEvent> out;
  Zone mezzanine = zone("mezz", square(0, 0, 1, 1));
  mezzanine.z_min = 2.0;
  tr.set_zones({0.0, {mezzanine}}, 0, out);
  tr.on_fix(1, "T0", 0.5, 0.5, 0.3, 0.0, 0, out);
  CHECK(out.empty());
  tr.on_fix(1, "T0", 0.5, 0.5, 2.5, 0.1, 0, out);
  REQUIRE(out.size() == 1);
  CHECK(out[0].enter);
}

TEST_CASE("replacing zones: unchanged zones keep their occupants, changed or removed ones emit exits", "[zones.tracker]") {
  ZoneTracker tr;
  std::vector<ZoneEvent> out;
  tr.set_zones({0.0, {zone("a", square(0, 0, 1, 1)), zone("b", square(0, 0, 2, 2)), zone("c", square(0, 0, 3, 3))}}, 0,
               out);
  tr.on_fix(7, "T0", 0.5, 0.5, 0, 10.0, 5000, out);
  REQUIRE(out.size() == 3);
  out.clear();
  // a renamed (same space), b reshaped, c removed, d new.
  Zone a = zone("a", square(0, 0, 1, 1));
  a.name = "renamed";
  tr.set_zones({0.0, {zone("d", square(0, 0, 4, 4)), a, zone("b", square(0, 0, 2, 2.5))}}, 9999, out);
  REQUIRE(out.size() == 2);
  for (const auto& e : out) {
    CHECK_FALSE(e.enter);
    CHECK(e.ts == 9999);
    CHECK(e.t == Approx(10.0));
    CHECK(e.run == 7);
  }
  CHECK(out[0].zone == "b");
  CHECK(out[1].zone == "c");
  CHECK(tr.occupants() == std::vector<std::vector<std::string>>{{}, {"T0"}, {}});
  out.clear();
  // The next fix enters the new and the reshaped zone; "a" stays without a second enter.
  tr.on_fix(7, "T0", 0.5, 0.5, 0, 10.1, 5100, out);
  REQUIRE(out.size() == 2);
  CHECK(out[0].zone == "d");
  CHECK(out[1].zone == "b");
}

TEST_CASE("state is bounded: tags beyond the cap are not tracked, and counted", "[zones.tracker]") {
  ZoneTracker tr(2);
  std::vector<ZoneEvent> out;
  tr.set_zones({0.0, {zone("a", square(0, 0, 1, 1))}}, 0, out);
  for (const char* tag : {"T0", "T1", "T2", "T3"}) tr.on_fix(1, tag, 0.5, 0.5, 0, 0, 0, out);
  CHECK(out.size() == 2);
  CHECK(tr.tracked_tags() == 2);
  CHECK(tr.untracked_fixes() == 2);
}
