#include "fusion/multilateration/anchor_geometry.h"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace uwbfuse::fusion::multilateration {

AnchorGeometry AnchorGeometry::fit(std::span<const Vec3> anchors) {
  AnchorGeometry g;
  g.n = static_cast<int>(anchors.size());
  if (g.n == 0) return g;
  for (const Vec3& a : anchors) g.centroid += a;
  g.centroid /= g.n;
  Mat3 scatter = Mat3::Zero();
  for (const Vec3& a : anchors) scatter += (a - g.centroid) * (a - g.centroid).transpose();
  scatter /= g.n;
  const Eigen::SelfAdjointEigenSolver<Mat3> es(scatter);
  const Vec3 ev = es.eigenvalues().cwiseMax(0.0);  // ascending
  g.thickness = std::sqrt(ev(0));
  g.width = std::sqrt(ev(1));
  g.extent = std::sqrt(ev(2));
  g.normal = es.eigenvectors().col(0).normalized();
  g.axis = es.eigenvectors().col(2).normalized();
  // With fewer than 3 anchors there is no plane: keep +z, the floor's normal.
  if (g.n < 3) g.normal = Vec3::UnitZ();
  const int up = std::abs(g.normal.z()) > 1e-6 ? 2 : 0;
  if (g.normal(up) < 0.0) g.normal = -g.normal;
  g.collinear = g.n < 3 || g.width < kCollinearRatio * g.extent;
  g.coplanar = g.n >= 3 && g.thickness < kCoplanarThickness;
  if (g.collinear && g.n >= 2) {
    const Vec3 vertical = Vec3::UnitZ() - g.axis.z() * g.axis;
    if (vertical.norm() > 0.3) {  // the line is not (nearly) vertical
      g.normal = vertical.normalized();
      g.coplanar = true;
    } else {
      g.coplanar = false;
    }
  }
  return g;
}

Vec3 AnchorGeometry::lateral(const Vec3& p, double& radius) const {
  radius = 0.0;
  if (!collinear || n < 2) return Vec3::Zero();
  const Vec3 d = p - centroid;
  const Vec3 r = d - axis.dot(d) * axis;
  radius = r.norm();
  if (radius < 1e-6) return Vec3::Zero();
  return axis.cross(r / radius);
}

}  // namespace uwbfuse::fusion::multilateration
