#include "fusion/rangeonly/anchor_plane.h"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace uwbfuse::fusion::rangeonly {

AnchorPlane AnchorPlane::fit(const Vec3* anchors, int n) {
  AnchorPlane pl;
  if (n < 3) return pl;
  for (int i = 0; i < n; ++i) pl.centroid += anchors[i];
  pl.centroid /= n;
  Mat3 scatter = Mat3::Zero();
  for (int i = 0; i < n; ++i) scatter += (anchors[i] - pl.centroid) * (anchors[i] - pl.centroid).transpose();
  const Eigen::SelfAdjointEigenSolver<Mat3> es(scatter);
  const Vec3 ev = es.eigenvalues();  // ascending
  if (!(ev(2) > 0.0) || ev(0) > 1e-4 * ev(2) || ev(1) < 1e-4 * ev(2)) return pl;  // a line, or spread
  pl.normal = es.eigenvectors().col(0).normalized();
  const int axis = std::abs(pl.normal.z()) > 1e-6 ? 2 : 0;
  if (pl.normal(axis) < 0.0) pl.normal = -pl.normal;
  pl.valid = true;
  return pl;
}

}  // namespace uwbfuse::fusion::rangeonly
