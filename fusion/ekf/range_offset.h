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

namespace uwbfuse::fusion::ekf {

// The 2D fix (at the tag's height p.z) that exact ranges |p - a_i| + c produce, and its
// Jacobians over p (x, y) and c: the loose update's measurement model once c is a state. To
// first order the fix is p + g c, but the map is far from linear at the paper's scale (c = 12 cm
// moves the fix at (0.3, 0.9) by 1.57 c, not g = 1.12 c), so the model is evaluated exactly: a
// few Gauss-Newton steps on the unweighted range residuals (the solver's cost with equal
// sigmas), Jacobians by central differences.
struct FixModel {
  bool ok = false;
  Eigen::Vector2d h = Eigen::Vector2d::Zero();   // predicted fix x, y (m)
  Eigen::Matrix2d dp = Eigen::Matrix2d::Zero();  // dh / d(p_x, p_y)
  Eigen::Vector2d dc = Eigen::Vector2d::Zero();  // dh / dc
};

inline bool fix_of_offset_ranges(std::span<const Vec3> anchors, const Vec3& p, double c,
                                 Eigen::Vector2d& f) {
  f = p.head<2>();
  for (int it = 0; it < 100; ++it) {  // linear convergence when c is large: many cheap steps
    Eigen::Matrix2d JtJ = Eigen::Matrix2d::Zero();
    Eigen::Vector2d Jtr = Eigen::Vector2d::Zero();
    for (const Vec3& a : anchors) {
      const Vec3 q(f.x(), f.y(), p.z());
      const double rho = (q - a).norm();
      if (rho < 1e-9) return false;
      const Eigen::Vector2d u = (q - a).head<2>() / rho;
      JtJ += u * u.transpose();
      Jtr += u * ((p - a).norm() + c - rho);
    }
    if (JtJ.determinant() < 1e-9) return false;
    const Eigen::Vector2d step = JtJ.ldlt().solve(Jtr);
    f += step;
    if (step.norm() < 1e-11) break;
  }
  return f.allFinite();
}

inline FixModel predict_fix_xy(std::span<const Vec3> anchors, const Vec3& p, double c) {
  FixModel m;
  if (anchors.size() < 3 || !fix_of_offset_ranges(anchors, p, c, m.h)) return m;
  constexpr double e = 1e-5;  // m
  Eigen::Vector2d fp, fm;
  for (int j = 0; j < 2; ++j) {
    Vec3 pp = p, pm = p;
    pp[j] += e;
    pm[j] -= e;
    if (!fix_of_offset_ranges(anchors, pp, c, fp) || !fix_of_offset_ranges(anchors, pm, c, fm)) return m;
    m.dp.col(j) = (fp - fm) / (2 * e);
  }
  if (!fix_of_offset_ranges(anchors, p, c + e, fp) || !fix_of_offset_ranges(anchors, p, c - e, fm)) return m;
  m.dc = (fp - fm) / (2 * e);
  m.ok = true;
  return m;
}

}  // namespace uwbfuse::fusion::ekf
