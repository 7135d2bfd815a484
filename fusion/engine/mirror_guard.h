#pragma once
// The mirror policy for (nearly) coplanar anchors (docs/fusion.md, "Mirror policy"). Ranges see
// a tag and its mirror image through the anchors' plane alike, and near the plane they say
// almost nothing about the height (a range depends on it to second order there, and a common
// range offset trades against it), so an estimate can slide through the plane without the tag
// moving, or bounce off the plane while the tag flies through it. Continuity decides:
// - a filter that comes out on the other side of the plane is allowed there only if its own
//   vertical velocity carried it: |v_n| above kMinSpeed and above kSigmas of its uncertainty,
//   towards the other side; otherwise it is put back (its mirror image);
// - a filter that enters the plane's blind band moving towards the plane and leaves it on the
//   side it came from, moving away at speed, without having stopped, has bounced where the tag
//   went through (a tag does not reverse exactly at the anchors' height at full speed): it is
//   put on the other side;
// - a filter more than kFloorSigmas sigma (and kFloorMargin) below the floor is put on the other
//   side, above it: no tag flies under the floor, and far from the plane a bounce
//   the two rules above missed (a crossing too slow or too uncertain to judge) shows there. Only
//   for a level plane, and a floor the owner trusts (well below every anchor). The test is
//   one-sided and the tag is at or above the floor, so a sound filter's height is this far
//   under it less than 7 % of the time, while a bounced one, whose mirror moves away from the
//   plane as fast as the tag does, crosses it within a few tenths of a second.
// Where a track starts is TagConfig::anchor_plane_side's business; from there this carries it.
#include <cmath>
#include <optional>

#include "fusion/multilateration/anchor_geometry.h"

namespace uwbfuse::fusion::engine {

struct MirrorVerdict {
  bool reflect = false;  // put the filter on the other side (its mirror image)
  bool crossed = false;  // its side changed
};

class MirrorGuard {
 public:
  static constexpr double kMinSpeed = 0.05;   // m/s: slower is not a crossing
  static constexpr double kSigmas = 2.0;
  static constexpr double kBand = 0.25;       // m: half-width of the blind band, at least
  static constexpr double kBounceSpeed = 0.15;  // m/s: entry and exit speeds of a bounce
  static constexpr double kMaxBandTime = 3.0;   // s: longer in the band is a hover, not a bounce
  static constexpr double kMaxSlowTime = 1.0;   // s slower than kBounceSpeed in the band: a stop
  static constexpr double kFloorSigmas = 1.5;
  static constexpr double kFloorMargin = 0.1;         // m below the floor before the rule acts
  static constexpr double kMinFloorClearance = 0.3;   // m from the floor up to the lowest anchor
  static constexpr double kMinLevel = 0.9;            // |normal.z| of a plane the floor rule trusts

  // floor_z: m, the floor's height, when the site has one kMinFloorClearance under every anchor.
  void start(const multilateration::AnchorGeometry& g, const Vec3& p, std::optional<double> floor_z = std::nullopt) {
    active_ = g.coplanar;
    geometry_ = g;
    side_ = g.signed_distance(p) >= 0.0 ? 1 : -1;
    in_band_ = false;
    floor_.reset();
    if (floor_z && std::abs(g.normal.z()) >= kMinLevel) floor_ = floor_z;
  }
  void clear() { active_ = false; }
  bool active() const { return active_; }
  int side() const { return side_; }
  // After the owner moved the filter to the other side itself.
  void set_side(int side) {
    side_ = side;
    in_band_ = false;
  }

  // t: s; p, v: the filter's antenna position and velocity (m, m/s); var_s, var_vn: the
  // variances of its distance to the plane and of its velocity along the normal.
  MirrorVerdict check(double t, const Vec3& p, const Vec3& v, double var_s, double var_vn) {
    MirrorVerdict out;
    if (!active_) return out;
    const double s = geometry_.signed_distance(p);
    const double vn = geometry_.normal.dot(v);
    const double band = kBand + std::min(2.0 * std::sqrt(std::max(var_s, 0.0)), 1.0);
    if (floor_) {
      // var_s is the height's variance too: floor_ is only kept for a level plane.
      const double below = *floor_ - p.z();
      // Its mirror image is above the floor: the plane is (the owner's clearance).
      if (below > kFloorMargin + kFloorSigmas * std::sqrt(std::max(var_s, 0.0))) {
        side_ = -side_;
        in_band_ = false;
        out.reflect = true;
        out.crossed = true;
        return out;
      }
    }
    if (s * side_ < 0.0) {
      const bool carried = vn * side_ < 0.0 && std::abs(vn) > kMinSpeed && vn * vn > kSigmas * kSigmas * var_vn;
      if (carried) {
        side_ = -side_;
        out.crossed = true;
      } else {
        out.reflect = true;
      }
      return out;  // still in the band either way
    }
    if (!in_band_) {
      if (std::abs(s) < band) {
        in_band_ = true;
        band_t_ = t;
        band_vn_ = vn;
        band_sure_ = vn * vn > kSigmas * kSigmas * var_vn;
        slow_time_ = 0.0;
        last_t_ = t;
      }
      return out;
    }
    if (std::abs(vn) < kBounceSpeed) slow_time_ += t - last_t_;
    last_t_ = t;
    if (std::abs(s) < band) return out;
    in_band_ = false;
    // Both speeds must be known, not just estimated: a filter that has just started (a common
    // range offset trading against its height) moves its estimate without the tag moving.
    const bool entered_towards = band_vn_ * side_ < 0.0 && std::abs(band_vn_) > kBounceSpeed && band_sure_;
    const bool leaves_away = vn * side_ > 0.0 && std::abs(vn) > kBounceSpeed && vn * vn > kSigmas * kSigmas * var_vn;
    const bool no_stop = t - band_t_ < kMaxBandTime && slow_time_ < kMaxSlowTime;
    if (entered_towards && leaves_away && no_stop) {
      side_ = -side_;
      out.reflect = true;
      out.crossed = true;
    }
    return out;
  }
  const multilateration::AnchorGeometry& geometry() const { return geometry_; }

 private:
  bool active_ = false;
  multilateration::AnchorGeometry geometry_;
  int side_ = 1;
  std::optional<double> floor_;  // m, the floor the rule acts on (none: no rule)
  bool in_band_ = false;
  double band_t_ = 0.0;    // s, when it entered the band
  double band_vn_ = 0.0;   // m/s, its normal velocity then
  bool band_sure_ = false; // that velocity was beyond kSigmas of its uncertainty
  double slow_time_ = 0.0; // s it spent there slower than kBounceSpeed
  double last_t_ = 0.0;    // s, the last check
};

}  // namespace uwbfuse::fusion::engine
