// robust_solve against known truth: exact ranges give the point back; a gross NLOS outlier
// loses its pull (Cauchy influence bound); coplanar anchors leave a mirror tie that the
// preferred side settles; the covariance matches the Monte-Carlo scatter of the solutions; the
// sensitivity G is the derivative of the fix with respect to each range (finite differences).
#include <catch2/catch.hpp>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <vector>

#include "fusion/multilateration/robust_solver.h"
#include "fusion/sim/random.h"

using namespace uwbfuse::fusion;
using namespace uwbfuse::fusion::multilateration;

namespace {

// Six anchors spanning height (not coplanar: thickness ~ 1.2 m).
const std::vector<Vec3> kRoom{{0.0, 0.0, 0.3}, {10.0, 0.0, 2.8}, {10.0, 8.0, 0.4},
                              {0.0, 8.0, 2.9}, {5.0, -0.5, 1.6}, {5.0, 8.5, 2.2}};

RobustSolveInput ranges_from(const std::vector<Vec3>& anchors, const Vec3& truth, double sigma,
                             const std::vector<double>& error = {}) {
  RobustSolveInput in;
  for (std::size_t k = 0; k < anchors.size(); ++k) {
    WindowRange w;
    w.anchor = anchors[k];
    w.anchor_index = static_cast<int>(k);
    w.d = (truth - anchors[k]).norm() + (k < error.size() ? error[k] : 0.0);
    w.sigma = sigma;
    in.add(w);
  }
  return in;
}

// Unit line-of-sight rows at p.
Eigen::MatrixXd los(const std::vector<Vec3>& anchors, const Vec3& p) {
  Eigen::MatrixXd H(anchors.size(), 3);
  for (std::size_t k = 0; k < anchors.size(); ++k) H.row(k) = (p - anchors[k]).normalized().transpose();
  return H;
}

}  // namespace

TEST_CASE("noise-free ranges give the point back without a hint", "[robust_solver]") {
  const AnchorGeometry g = AnchorGeometry::fit(kRoom);
  REQUIRE_FALSE(g.coplanar);
  for (const Vec3& truth : {Vec3(3.2, 4.1, 1.3), Vec3(8.5, 1.0, 0.9), Vec3(5.0, 4.0, 2.5), Vec3(1.0, 7.0, 0.2)}) {
    const RobustSolution s = robust_solve(ranges_from(kRoom, truth, 0.05), g);
    INFO("truth " << truth.transpose() << " got " << s.p.transpose());
    REQUIRE(s.ok);
    CHECK((s.p - truth).norm() < 1e-6);
    CHECK(s.inliers == 6);
    CHECK(s.anchors == 6);
    CHECK(s.scale == Approx(1.0));  // zero residuals: no inflation
    CHECK_FALSE(s.mirror_tie);
  }
}

TEST_CASE("a known height holds z", "[robust_solver]") {
  const AnchorGeometry g = AnchorGeometry::fit(kRoom);
  const Vec3 truth(6.0, 3.0, 1.1);
  RobustSolveInput in = ranges_from(kRoom, truth, 0.05);
  in.tag_height = 1.1;
  const RobustSolution s = robust_solve(in, g);
  REQUIRE(s.ok);
  CHECK((s.p - truth).norm() < 1e-6);
  CHECK(s.cov(2, 2) == 0.0);
}

TEST_CASE("one gross outlier among six anchors loses its pull", "[robust_solver]") {
  const AnchorGeometry g = AnchorGeometry::fit(kRoom);
  const Vec3 truth(3.2, 4.1, 1.3);
  const double sigma = 0.05;
  for (int bad = 0; bad < 6; ++bad) {
    std::vector<double> e(6, 0.0);
    e[bad] = 2.0;  // NLOS: +2 m
    const RobustSolution s = robust_solve(ranges_from(kRoom, truth, sigma, e), g);
    INFO("outlier on anchor " << bad << ": " << s.p.transpose());
    REQUIRE(s.ok);
    // Bound: a Cauchy-weighted residual r pulls like a range error of w r = r / (1 + (r / 2.5
    // sigma)^2), about (2.5 sigma)^2 / r = 7.8 mm at r = 2 m, which the other five ranges turn
    // into a position error through their gain (H5^T H5)^-1 h_bad (H5: the inliers' unit
    // rows; a vertical DOP of several for this room). Twice that, plus 1 mm; least squares
    // would move the fix by 2 m x |(H^T H)^-1 h| instead (decimetres to a metre).
    const Eigen::MatrixXd H = los(kRoom, truth);
    Eigen::MatrixXd H5(5, 3);
    for (int k = 0, j = 0; k < 6; ++k)
      if (k != bad) H5.row(j++) = H.row(k);
    const Vec3 gain = (H5.transpose() * H5).ldlt().solve(Vec3(H.row(bad).transpose()));
    const double r = 2.0, c = 2.5 * sigma;
    const double bound = 2.0 * r / (1.0 + r * r / (c * c)) * gain.norm() + 1e-3;
    INFO("bound " << bound << " m");
    CHECK(bound < 0.1);  // "a few cm" (the worst anchor here has a vertical gain of ~4)
    CHECK((s.p - truth).norm() < bound);
    const Eigen::Vector3d ls_shift = (H.transpose() * H).ldlt().solve(H.transpose() * Eigen::VectorXd(Eigen::Map<Eigen::VectorXd>(e.data(), 6)));
    CHECK(ls_shift.norm() > 5.0 * (s.p - truth).norm());
    // The outlier's weight: its normalised residual at the fix is ~40, weight 1 / (1 + 256);
    // its influence on the fix (the sensitivity column) is small next to the inliers'.
    const double nu_bad = ((s.p - kRoom[bad]).norm() - (truth - kRoom[bad]).norm() - 2.0) / sigma;
    CHECK(std::abs(nu_bad) > 30.0);
    double g_inlier_min = 1e9;
    for (int k = 0; k < 6; ++k)
      if (k != bad) g_inlier_min = std::min(g_inlier_min, s.G.col(k).norm());
    CHECK(s.G.col(bad).norm() < 0.05 * g_inlier_min);
    CHECK(s.inliers == 5);
    CHECK(s.anchors == 5);
  }
}

TEST_CASE("coplanar anchors: the preferred side settles the mirror tie", "[robust_solver]") {
  // Five ceiling anchors at 2.75 m (the ceiling-cart site); the tag 1.75 m below.
  const std::vector<Vec3> ceiling{{0.30, 0.25, 2.75}, {7.70, 0.35, 2.75}, {7.65, 5.70, 2.75},
                                  {0.35, 5.75, 2.75}, {4.05, 5.80, 2.75}};
  const AnchorGeometry g = AnchorGeometry::fit(ceiling);
  REQUIRE(g.coplanar);
  REQUIRE(g.normal.z() > 0.99);
  for (const Vec3& truth : {Vec3(3.0, 2.0, 1.0), Vec3(6.5, 4.5, 0.3), Vec3(1.5, 1.2, 2.0)}) {
    const Vec3 mirror(truth.x(), truth.y(), 2.0 * 2.75 - truth.z());
    for (const int side : {-1, +1}) {
      RobustSolveInput in = ranges_from(ceiling, truth, 0.1);
      in.preferred_side = side;
      const RobustSolution s = robust_solve(in, g);
      INFO("truth " << truth.transpose() << " side " << side << " got " << s.p.transpose());
      REQUIRE(s.ok);
      CHECK(s.mirror_tie);
      const Vec3& want = side < 0 ? truth : mirror;  // normal +z: -1 is below the ceiling
      CHECK((s.p - want).norm() < 1e-4);
      CHECK(g.signed_distance(s.p) * side > 0.0);
    }
  }
}

TEST_CASE("the covariance matches the Monte-Carlo scatter of the solutions", "[robust_solver]") {
  // Eight anchors, tag inside; Gaussian range noise of the configured sigma (no outliers).
  const std::vector<Vec3> anchors{{0.0, 0.0, 0.3}, {10.0, 0.0, 2.8}, {10.0, 8.0, 0.4}, {0.0, 8.0, 2.9},
                                  {5.0, -0.5, 1.6}, {5.0, 8.5, 2.2}, {-0.5, 4.0, 1.5}, {10.5, 4.0, 1.2}};
  const AnchorGeometry g = AnchorGeometry::fit(anchors);
  const Vec3 truth(4.0, 3.5, 1.2);
  const double sigma = 0.05;
  sim::Rng rng(2024);
  const int trials = 4000;
  std::vector<Vec3> sol;
  Mat3 mean_cov = Mat3::Zero();
  sol.reserve(trials);
  for (int t = 0; t < trials; ++t) {
    std::vector<double> e(anchors.size());
    for (double& x : e) x = sigma * rng.normal();
    const RobustSolution s = robust_solve(ranges_from(anchors, truth, sigma, e), g);
    REQUIRE(s.ok);
    sol.push_back(s.p);
    mean_cov += s.cov;
  }
  mean_cov /= trials;
  Vec3 mean = Vec3::Zero();
  for (const Vec3& p : sol) mean += p;
  mean /= trials;
  Mat3 scatter = Mat3::Zero();
  for (const Vec3& p : sol) scatter += (p - mean) * (p - mean).transpose();
  scatter /= trials - 1;
  // Unbiased: the mean is within 4 standard errors of the truth.
  for (int i = 0; i < 3; ++i) CHECK(std::abs(mean(i) - truth(i)) < 4.0 * std::sqrt(scatter(i, i) / trials));
  // The least-squares covariance sigma^2 (H^T H)^-1 is the closed form for this noise.
  const Eigen::MatrixXd H = los(anchors, truth);
  const Mat3 ls_cov = sigma * sigma * Mat3((H.transpose() * H).inverse());
  // Generalised ratios: eigenvalues of scatter^-1/2 C scatter^-1/2, in every direction.
  auto ratios = [&](const Mat3& C) {
    const Eigen::SelfAdjointEigenSolver<Mat3> es(scatter);
    const Mat3 W = es.operatorInverseSqrt();
    return Eigen::SelfAdjointEigenSolver<Mat3>(W * C * W).eigenvalues();
  };
  const Vec3 r_ls = ratios(ls_cov);
  const Vec3 r_rep = ratios(mean_cov);
  INFO("reported / scatter " << r_rep.transpose() << "; least squares / scatter " << r_ls.transpose());
  // With 4000 trials a variance is known to about +-2.2 % (1 sigma): least squares must agree.
  CHECK(r_ls.minCoeff() > 0.9);
  CHECK(r_ls.maxCoeff() < 1.12);
  // The reported covariance: within 0.7-1.4 of the scatter in every direction. It is expected on
  // the conservative side: the Cauchy weights of Gaussian residuals average about 0.87 (less
  // information in J^T W J) and the scale is floored at 1 (never shrinks the covariance); at the
  // time of writing the ratios were about 1.2-1.3.
  CHECK(r_rep.minCoeff() > 0.7);
  CHECK(r_rep.maxCoeff() < 1.4);
}

TEST_CASE("G is the fix's sensitivity to each range's error", "[robust_solver]") {
  const AnchorGeometry g = AnchorGeometry::fit(kRoom);
  const Vec3 truth(3.2, 4.1, 1.3);
  const RobustSolution s0 = robust_solve(ranges_from(kRoom, truth, 0.05), g);
  REQUIRE(s0.ok);
  const double h = 1e-4;  // 0.1 mm: linear regime (residual weights stay ~1)
  for (int k = 0; k < 6; ++k) {
    std::vector<double> e(6, 0.0);
    e[k] = h;
    const RobustSolution s = robust_solve(ranges_from(kRoom, truth, 0.05, e), g);
    REQUIRE(s.ok);
    const Vec3 fd = (s.p - s0.p) / h;
    INFO("range " << k << " fd " << fd.transpose() << " G " << s0.G.col(k).transpose());
    CHECK((fd - s0.G.col(k)).norm() < 0.02 * std::max(1.0, fd.norm()));
  }
  // Exact ranges: G equals the least-squares gain (H^T H)^-1 H^T up to the weak prior.
  const Eigen::MatrixXd H = los(kRoom, truth);
  const Eigen::MatrixXd K = (H.transpose() * H).inverse() * H.transpose();
  CHECK((s0.G.leftCols(6) - K).norm() < 1e-2);
}
