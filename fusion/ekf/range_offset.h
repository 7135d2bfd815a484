#pragma once
// How the tag's common range offset c moves a multilateration fix, to first order. The
// least-squares fix of ranges |p - a_i| + c lies at p + g c, with
//   g = (J^T J)^-1 J^T 1,   J's rows u_i^T = (p - a_i)^T / |p - a_i|
// (only x, y in 2D: the height is known). The filter needs g wherever a UWB fix meets its state:
// the fix predicted from the state is p + g c, so the engine can start, gate and reset the
// filter from fixes that carry the offset without mistaking it for position.
#include <Eigen/Cholesky>
#include <span>

#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::ekf {

// Zero if the geometry is degenerate (fewer ranges than unknowns, or collinear anchors in 2D).
inline Vec3 fix_offset_sensitivity(std::span<const Vec3> anchors, const Vec3& p, bool two_d) {
  Mat3 JtJ = Mat3::Zero();
  Vec3 Jt1 = Vec3::Zero();
  for (const Vec3& a : anchors) {
    const Vec3 diff = p - a;
    const double rho = diff.norm();
    if (rho < 1e-9) continue;
    Vec3 u = diff / rho;
    if (two_d) u.z() = 0.0;
    JtJ += u * u.transpose();
    Jt1 += u;
  }
  const int dim = two_d ? 2 : 3;
  if (static_cast<int>(anchors.size()) <= dim - 1) return Vec3::Zero();
  if (two_d) {
    const Eigen::Matrix2d A = JtJ.topLeftCorner<2, 2>();
    if (A.determinant() < 1e-9 * (A.trace() * A.trace() + 1e-300)) return Vec3::Zero();
    Vec3 g = Vec3::Zero();
    g.head<2>() = A.ldlt().solve(Jt1.head<2>());
    return g;
  }
  if (JtJ.determinant() < 1e-9) return Vec3::Zero();
  return JtJ.ldlt().solve(Jt1);
}

}  // namespace uwbfuse::fusion::ekf
