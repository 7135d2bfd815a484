#pragma once
// A site's fixed layout: where the anchors are and what solid obstacles (racks) stand between
// them. The anchor-to-anchor ranges are only made for pairs whose straight line misses every
// obstacle.
#include <utility>
#include <vector>

#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::sim {

struct Box {  // axis-aligned, m
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();
};

struct Site {
  std::vector<Vec3> anchors;  // "A0", "A1", ... in this order, m
  std::vector<Box> obstacles;
};

// Whether the segment a-b passes through the box (slab test).
inline bool segment_hits(const Vec3& a, const Vec3& b, const Box& box) {
  double t0 = 0.0, t1 = 1.0;
  const Vec3 d = b - a;
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0.0) {
      if (a[i] < box.lo[i] || a[i] > box.hi[i]) return false;
      continue;
    }
    double ta = (box.lo[i] - a[i]) / d[i], tb = (box.hi[i] - a[i]) / d[i];
    if (ta > tb) std::swap(ta, tb);
    t0 = ta > t0 ? ta : t0;
    t1 = tb < t1 ? tb : t1;
    if (t0 > t1) return false;
  }
  return true;
}

// Anchor pairs (i < j) with nothing in between.
inline std::vector<std::pair<int, int>> line_of_sight_pairs(const Site& site) {
  std::vector<std::pair<int, int>> out;
  const int n = static_cast<int>(site.anchors.size());
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      bool clear = true;
      for (const Box& b : site.obstacles) clear = clear && !segment_hits(site.anchors[i], site.anchors[j], b);
      if (clear) out.emplace_back(i, j);
    }
  return out;
}

}  // namespace uwbfuse::fusion::sim
