#pragma once
// Plane geometry of a zone's outline: point in polygon and the self-intersection check a zone is
// validated with. Coordinates in metres on the site's plan (x, y).
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace uwbfuse::zones {

struct Point2 {
  double x = 0.0, y = 0.0;
  bool operator==(const Point2&) const = default;
};
using Polygon = std::vector<Point2>;  // vertices in order, the last joined back to the first

// Even-odd rule. A point on an edge or a vertex is inside: a tag standing on the boundary line
// belongs to the zone, and the answer does not flip with rounding along an axis-aligned edge.
bool point_in_polygon(const Polygon& polygon, Point2 p);

// Why `polygon` cannot be a zone's outline, or nullopt when it can: fewer than 3 vertices, a
// vertex repeating the one before it, two edges that cross or touch (other than neighbours at
// their shared vertex), a neighbour folding back onto its edge, or no area at all.
// `vertex` is set when one vertex is to blame (for the message's field name).
struct OutlineProblem {
  std::string message;
  std::optional<std::size_t> vertex;
};
std::optional<OutlineProblem> outline_problem(const Polygon& polygon);

// The axis-aligned box around a polygon (metres); a point outside it is outside the polygon,
// which rejects most zones of a site with four comparisons instead of a walk along every edge.
struct Bounds {
  double min_x = 0, min_y = 0, max_x = 0, max_y = 0;
  bool contains(Point2 p) const { return p.x >= min_x && p.x <= max_x && p.y >= min_y && p.y <= max_y; }
};
Bounds bounds_of(const Polygon& polygon);

// Twice the signed area (positive counter-clockwise), m^2.
double twice_signed_area(const Polygon& polygon);

}  // namespace uwbfuse::zones
