#include "server/zones/zone_geometry.h"

#include <algorithm>
#include <cmath>

namespace uwbfuse::zones {
namespace {

double cross(Point2 o, Point2 a, Point2 b) { return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x); }

int sign(double v) { return (v > 0) - (v < 0); }

// q on segment pr, given that the three are collinear.
bool within(Point2 p, Point2 q, Point2 r) {
  return q.x <= std::max(p.x, r.x) && q.x >= std::min(p.x, r.x) && q.y <= std::max(p.y, r.y) &&
         q.y >= std::min(p.y, r.y);
}

bool on_segment(Point2 a, Point2 b, Point2 p) { return cross(a, b, p) == 0.0 && within(a, p, b); }

// Whether segments ab and cd share any point (crossing, touching or overlapping).
bool segments_meet(Point2 a, Point2 b, Point2 c, Point2 d) {
  const int o1 = sign(cross(a, b, c)), o2 = sign(cross(a, b, d)), o3 = sign(cross(c, d, a)), o4 = sign(cross(c, d, b));
  if (o1 != o2 && o3 != o4) return true;
  return (o1 == 0 && within(a, c, b)) || (o2 == 0 && within(a, d, b)) || (o3 == 0 && within(c, a, d)) ||
         (o4 == 0 && within(c, b, d));
}

}  // namespace

bool point_in_polygon(const Polygon& poly, Point2 p) {
  const std::size_t n = poly.size();
  if (n < 3) return false;
  bool inside = false;
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Point2 a = poly[j], b = poly[i];
    if (on_segment(a, b, p)) return true;
    // Half-open in y, so a ray through a vertex counts it once.
    if ((b.y > p.y) != (a.y > p.y)) {
      const double x_cross = b.x + (p.y - b.y) * (a.x - b.x) / (a.y - b.y);
      if (p.x < x_cross) inside = !inside;
    }
  }
  return inside;
}

Bounds bounds_of(const Polygon& poly) {
  if (poly.empty()) return {};
  Bounds b{poly[0].x, poly[0].y, poly[0].x, poly[0].y};
  for (const Point2& p : poly) {
    b.min_x = std::min(b.min_x, p.x);
    b.max_x = std::max(b.max_x, p.x);
    b.min_y = std::min(b.min_y, p.y);
    b.max_y = std::max(b.max_y, p.y);
  }
  return b;
}

double twice_signed_area(const Polygon& poly) {
  double s = 0.0;
  for (std::size_t i = 0, n = poly.size(); i < n; ++i) {
    const Point2 a = poly[i], b = poly[(i + 1) % n];
    s += a.x * b.y - b.x * a.y;
  }
  return s;
}

std::optional<OutlineProblem> outline_problem(const Polygon& poly) {
  const std::size_t n = poly.size();
  if (n < 3) return OutlineProblem{"expected at least 3 points [x, y] (metres), got " + std::to_string(n), std::nullopt};
  for (std::size_t i = 0; i < n; ++i)
    if (poly[i] == poly[(i + n - 1) % n])
      return OutlineProblem{"repeats the point before it (each edge needs two distinct ends)", i};
  for (std::size_t i = 0; i < n; ++i) {
    const Point2 a = poly[i], b = poly[(i + 1) % n];
    for (std::size_t j = i + 1; j < n; ++j) {
      const Point2 c = poly[j], d = poly[(j + 1) % n];
      const bool next = j == i + 1, prev = i == 0 && j == n - 1;
      if (next || prev) {
        // Neighbours share a vertex; they are wrong only when one folds back along the other.
        const Point2 far = next ? d : c;
        const Point2 shared_other_a = next ? a : b;
        if (cross(a, b, far) == 0.0 && (on_segment(a, b, far) || on_segment(c, d, shared_other_a)))
          return OutlineProblem{"edges " + std::to_string(i) + " and " + std::to_string(j) +
                                    " fold back onto each other (a zone's outline must not cross or touch itself)",
                                std::nullopt};
        continue;
      }
      if (segments_meet(a, b, c, d))
        return OutlineProblem{"edges " + std::to_string(i) + " and " + std::to_string(j) +
                                  " cross or touch (a zone's outline must not cross or touch itself; edge k runs "
                                  "from point k to point k+1)",
                              std::nullopt};
    }
  }
  if (twice_signed_area(poly) == 0.0) return OutlineProblem{"has no area (its points lie on one line)", std::nullopt};
  return std::nullopt;
}

}  // namespace uwbfuse::zones
