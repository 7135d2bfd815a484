#include "fusion/survey/frame_fit.h"

#include <cmath>

namespace uwbfuse::fusion::survey {
namespace {

// The best proper rotation + translation for already-(un)reflected points: the angle maximising
// sum to_k . R from_k about the centroids is atan2(sum cross, sum dot).
FrameFit fit_proper(const std::vector<Vec3>& from, const std::vector<Vec3>& to, bool reflect) {
  FrameFit f;
  f.reflected = reflect;
  f.points = static_cast<int>(from.size());
  const double sy = reflect ? -1.0 : 1.0;
  double fx = 0, fy = 0, tx = 0, ty = 0;
  for (std::size_t k = 0; k < from.size(); ++k) {
    fx += from[k].x();
    fy += sy * from[k].y();
    tx += to[k].x();
    ty += to[k].y();
  }
  const double n = static_cast<double>(from.size());
  fx /= n, fy /= n, tx /= n, ty /= n;
  double dot = 0, cross = 0, spread = 0;
  for (std::size_t k = 0; k < from.size(); ++k) {
    const double ax = from[k].x() - fx, ay = sy * from[k].y() - fy;
    const double bx = to[k].x() - tx, by = to[k].y() - ty;
    dot += ax * bx + ay * by;
    cross += ax * by - ay * bx;
    spread += ax * ax + ay * ay;
  }
  if (!(spread > 1e-12)) return f;
  f.rotation_rad = std::atan2(cross, dot);
  const double c = std::cos(f.rotation_rad), s = std::sin(f.rotation_rad);
  f.translation = Vec3(tx - (c * fx - s * fy), ty - (s * fx + c * fy), 0.0);
  f.ok = true;
  double sum = 0;
  for (std::size_t k = 0; k < from.size(); ++k) sum += (f.apply(from[k]) - to[k]).head<2>().squaredNorm();
  f.rms_m = std::sqrt(sum / n);
  return f;
}

}  // namespace

Vec3 FrameFit::apply(const Vec3& p) const {
  const double c = std::cos(rotation_rad), s = std::sin(rotation_rad);
  const double y = reflected ? -p.y() : p.y();
  return Vec3(c * p.x() - s * y + translation.x(), s * p.x() + c * y + translation.y(), p.z());
}

Vec3 FrameFit::apply_sigma(const Vec3& sigma) const {
  const double c = std::cos(rotation_rad), s = std::sin(rotation_rad);
  return Vec3(std::hypot(c * sigma.x(), s * sigma.y()), std::hypot(s * sigma.x(), c * sigma.y()), sigma.z());
}

FrameFit fit_rigid_2d(const std::vector<Vec3>& from, const std::vector<Vec3>& to) {
  if (from.size() != to.size() || from.size() < 2) return {};
  const FrameFit proper = fit_proper(from, to, false);
  const FrameFit mirrored = fit_proper(from, to, true);
  if (!proper.ok) return proper;
  // Two points (or a line) fit both ways equally: no reflection unless it is clearly better.
  return mirrored.ok && mirrored.rms_m < proper.rms_m - 1e-9 ? mirrored : proper;
}

}  // namespace uwbfuse::fusion::survey
