#pragma once
// The mirror policy for (nearly) coplanar anchors (docs/fusion.md, "Mirror policy"). Ranges see
// a tag and its mirror image through the anchors' plane alike, and near the plane they say
// almost nothing about the height, so an estimate can slide through the plane without the tag
// moving (a common range offset trades against the height there). A filter is therefore kept on
// the side it is on, and allowed to cross only when its own vertical velocity carries it
// through: |v_n| above min_speed and above `sigmas` of its uncertainty, towards the other side.
// That is continuity, not a constraint: a drone climbing through the plane crosses.
#include "fusion/multilateration/anchor_geometry.h"

namespace uwbfuse::fusion::engine {

struct MirrorVerdict {
  bool reflect = false;  // the filter slid across: put it back (its mirror image)
  bool crossed = false;  // it crossed with its velocity: its side changed
};

class MirrorGuard {
 public:
  static constexpr double kMinSpeed = 0.05;  // m/s
  static constexpr double kSigmas = 2.0;

  void start(const multilateration::AnchorGeometry& g, const Vec3& p) {
    active_ = g.coplanar;
    geometry_ = g;
    side_ = g.signed_distance(p) >= 0.0 ? 1 : -1;
  }
  void clear() { active_ = false; }
  int side() const { return side_; }

  // p, v: the filter's antenna position and velocity (m, m/s); var_vn: the variance of v along
  // the plane's normal (m^2/s^2).
  MirrorVerdict check(const Vec3& p, const Vec3& v, double var_vn) {
    MirrorVerdict out;
    if (!active_) return out;
    const double s = geometry_.signed_distance(p);
    if (s * side_ >= 0.0) return out;
    const double vn = geometry_.normal.dot(v);
    const bool carried = vn * side_ < 0.0 && std::abs(vn) > kMinSpeed && vn * vn > kSigmas * kSigmas * var_vn;
    if (carried) {
      side_ = -side_;
      out.crossed = true;
    } else {
      out.reflect = true;
    }
    return out;
  }
  const multilateration::AnchorGeometry& geometry() const { return geometry_; }

 private:
  bool active_ = false;
  multilateration::AnchorGeometry geometry_;
  int side_ = 1;
};

}  // namespace uwbfuse::fusion::engine
