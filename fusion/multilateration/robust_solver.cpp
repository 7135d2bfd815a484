#include "fusion/multilateration/robust_solver.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

#include "fusion/core/kalman.h"

namespace uwbfuse::fusion::multilateration {
namespace {

constexpr double kCauchy = 2.5;           // Cauchy scale, in sigmas
constexpr double kPriorSigmaH = 30.0;     // m: a weak prior keeps singular directions finite
constexpr double kPriorSigmaV = 10.0;     // m
constexpr int kIterations = 25;

struct Candidate {
  Vec3 p;
  double cost = std::numeric_limits<double>::infinity();
};

// A robust fit can tell which range is wrong only when at least two anchors are redundant:
// with one, dropping any single range fits the rest exactly, and the Cauchy cost then prefers
// some wrong point that fits three ranges over the right one that fits four with noise
// (far tags, e.g. 50 m from four clustered anchors). There the fit is least squares and an
// inconsistency shows as a larger scale (covariance) instead.
struct Loss {
  bool robust = true;
  double cost(double nu) const { return robust ? kCauchy * kCauchy * std::log1p(nu * nu / (kCauchy * kCauchy)) : nu * nu; }
  double weight(double nu) const { return robust ? 1.0 / (1.0 + nu * nu / (kCauchy * kCauchy)) : 1.0; }
};

int distinct_anchors(const RobustSolveInput& in) {
  int m = 0;
  for (int i = 0; i < in.n; ++i) {
    bool seen = false;
    for (int j = 0; j < i && !seen; ++j) seen = in.ranges[j].anchor_index == in.ranges[i].anchor_index;
    m += seen ? 0 : 1;
  }
  return m;
}

double cost_at(const RobustSolveInput& in, const Loss& loss, const Vec3& p) {
  double c = 0.0;
  for (int i = 0; i < in.n; ++i) {
    const WindowRange& r = in.ranges[i];
    c += loss.cost((r.d - (p - r.anchor).norm()) / r.sigma);
  }
  return c;
}

// Damped IRLS Gauss-Newton from `start`; z held when the tag's height is known.
Candidate refine(const RobustSolveInput& in, const Loss& loss, Vec3 p) {
  const bool fixed_z = std::isfinite(in.tag_height);
  if (fixed_z) p.z() = in.tag_height;
  double c = cost_at(in, loss, p);
  double lambda = 1e-3;
  for (int it = 0; it < kIterations; ++it) {
    Mat3 N = Mat3::Zero();
    Vec3 g = Vec3::Zero();
    for (int i = 0; i < in.n; ++i) {
      const WindowRange& r = in.ranges[i];
      const Vec3 diff = p - r.anchor;
      const double rho = diff.norm();
      if (rho < 1e-9) continue;
      const Vec3 u = diff / rho;
      const double nu = (r.d - rho) / r.sigma;
      const double w = loss.weight(nu) / (r.sigma * r.sigma);
      N += w * u * u.transpose();
      g += w * u * (r.d - rho);
    }
    if (fixed_z) {
      N.row(2).setZero();
      N.col(2).setZero();
      N(2, 2) = 1.0;
      g(2) = 0.0;
    }
    bool improved = false;
    for (int tries = 0; tries < 8 && !improved; ++tries) {
      Mat3 A = N;
      A.diagonal() += lambda * (N.diagonal().cwiseMax(1e-6));
      const Eigen::LLT<Mat3> llt(A);  // damped normal matrix: positive definite
      if (llt.info() != Eigen::Success) break;
      const Vec3 step = llt.solve(g);
      if (!step.allFinite()) break;
      const Vec3 trial = p + step;
      const double ct = cost_at(in, loss, trial);
      if (ct <= c) {
        improved = true;
        const double gain = c - ct;
        p = trial;
        c = ct;
        lambda = std::max(lambda * 0.3, 1e-6);
        // 0.1 mm: three orders below the ranges' noise.
        if (step.norm() < 1e-4 || gain < 1e-9 * (1.0 + c)) return {p, c};
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  return {p, c};
}

// Starting points that need no hint: linear LS on the latest range per anchor (3D when the
// anchors span height, else in their plane with the height from the first sphere, both sides).
int blind_starts(const RobustSolveInput& in, const AnchorGeometry& geo, std::array<Vec3, 6>& out) {
  int n = 0;
  // Latest range per anchor index.
  std::array<int, kMaxWindow> pick{};
  int m = 0;
  for (int i = in.n - 1; i >= 0; --i) {
    bool seen = false;
    for (int j = 0; j < m; ++j) seen = seen || in.ranges[pick[j]].anchor_index == in.ranges[i].anchor_index;
    if (!seen) pick[m++] = i;
  }
  if (m >= 3) {
    // In-plane coordinates (e1, e2 spanning the anchors' plane): subtracting the first sphere
    // cancels the quadratic terms; with coplanar anchors the height drops out as well.
    const Vec3 e3 = geo.normal;
    const Vec3 e1 = geo.axis;
    const Vec3 e2 = e3.cross(e1);
    const bool solve3 = !geo.coplanar && m >= 4;
    const int K = solve3 ? 3 : 2;
    Eigen::Matrix<double, kMaxWindow, 3> A = Eigen::Matrix<double, kMaxWindow, 3>::Zero();
    Eigen::Matrix<double, kMaxWindow, 1> Y = Eigen::Matrix<double, kMaxWindow, 1>::Zero();
    auto local = [&](const Vec3& a) { const Vec3 d = a - geo.centroid; return Vec3(e1.dot(d), e2.dot(d), e3.dot(d)); };
    const WindowRange& r0 = in.ranges[pick[0]];
    const Vec3 a0 = local(r0.anchor);
    for (int j = 1; j < m; ++j) {
      const WindowRange& r = in.ranges[pick[j]];
      const Vec3 a = local(r.anchor);
      for (int k = 0; k < K; ++k) A(j - 1, k) = 2.0 * (a(k) - a0(k));
      Y(j - 1) = r0.d * r0.d - r.d * r.d + a.head(K).squaredNorm() - a0.head(K).squaredNorm();
      if (K == 2) Y(j - 1) += a(2) * a(2) - a0(2) * a0(2);  // residual thickness: a small correction
    }
    const auto Ak = A.topLeftCorner(m - 1, K);
    const Eigen::MatrixXd AtA = Ak.transpose() * Ak;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(AtA, Eigen::EigenvaluesOnly);
    if (eig.eigenvalues()(K - 1) > 0.0 && eig.eigenvalues()(0) > 1e-9 * eig.eigenvalues()(K - 1)) {
      const Eigen::VectorXd L = AtA.ldlt().solve(Ak.transpose() * Y.head(m - 1));
      Vec3 q = Vec3::Zero();
      q.head(K) = L;
      if (K == 3) {
        out[n++] = geo.centroid + q(0) * e1 + q(1) * e2 + q(2) * e3;
      } else {
        const double h2 = r0.d * r0.d - (q.head<2>() - a0.head<2>()).squaredNorm();
        const double h = std::sqrt(std::max(h2, 0.0)) + 1e-3;  // off the plane: a defined gradient
        out[n++] = geo.centroid + q(0) * e1 + q(1) * e2 + h * e3;
        out[n++] = geo.centroid + q(0) * e1 + q(1) * e2 - h * e3;
      }
    }
  }
  // The centroid, one metre either side of the plane (or above and below a line).
  out[n++] = geo.centroid + geo.normal;
  out[n++] = geo.centroid - geo.normal;
  return n;
}

}  // namespace

RobustSolution robust_solve(const RobustSolveInput& in, const AnchorGeometry& geo) {
  RobustSolution s;
  if (in.n < 3) return s;
  std::array<Vec3, 8> starts;
  int ns = 0;
  if (in.has_hint) {
    starts[ns++] = in.hint;
    if (geo.coplanar) starts[ns++] = geo.mirror(in.hint);
  }
  const bool fixed_z = std::isfinite(in.tag_height);
  const Loss loss{distinct_anchors(in) - (fixed_z ? 2 : 3) >= 2};
  std::array<Candidate, 8> cand;
  int best = -1;
  auto try_starts = [&](int from) {
    for (int i = from; i < ns; ++i) {
      cand[i] = refine(in, loss, starts[i]);
      if (cand[i].p.allFinite() && (best < 0 || cand[i].cost < cand[best].cost)) best = i;
    }
  };
  try_starts(0);
  // The blind starts look for a solution the hint cannot reach; when the hint's fits the ranges
  // (cost within the chi-square 99.9 % of its residuals) a distant one could at best tie, and a
  // tie goes to the hint anyway.
  const bool hint_fits = best >= 0 && cand[best].cost <= core::chi2_999(in.n);
  if (!hint_fits) {
    std::array<Vec3, 6> blind;
    const int nb = blind_starts(in, geo, blind);
    const int from = ns;
    for (int i = 0; i < nb && ns < 8; ++i) starts[ns++] = blind[i];
    try_starts(from);
  }
  if (best < 0) return s;
  // Far tags and clustered anchors leave distant positions fitting about as well (a point and its
  // reflection through the cluster): continuity decides, the candidate nearest the hint.
  if (in.has_hint) {
    int near = best;
    for (int i = 0; i < ns; ++i)
      if (cand[i].p.allFinite() && cand[i].cost - cand[best].cost < kAmbiguousCost &&
          (cand[i].p - in.hint).norm() < (cand[near].p - in.hint).norm())
        near = i;
    if ((cand[near].p - cand[best].p).norm() > 1.0) {
      s.mirror_tie = true;
      best = near;
    }
  }
  Vec3 p = cand[best].p;
  // A mirror tie: some candidate on the other side of the plane fits as well.
  if (geo.coplanar && !std::isfinite(in.tag_height) && !s.mirror_tie) {
    const double side = geo.signed_distance(p);
    for (int i = 0; i < ns; ++i) {
      const double si = geo.signed_distance(cand[i].p);
      if (si * side < 0.0 && cand[i].cost - cand[best].cost < kAmbiguousCost &&
          (cand[i].p - geo.mirror(p)).norm() < 0.5 + 0.2 * std::abs(side)) {
        s.mirror_tie = true;
        const int want = in.has_hint ? (geo.signed_distance(in.hint) >= 0.0 ? 1 : -1) : in.preferred_side;
        if (want != 0 && si * want > 0.0) p = cand[i].p;
        break;
      }
    }
  }

  // Covariance and sensitivity at the chosen solution, with the final IRLS weights.
  Mat3 N = Mat3::Zero();
  Eigen::Matrix<double, 3, kMaxWindow> Jw = Eigen::Matrix<double, 3, kMaxWindow>::Zero();
  double ss = 0.0, wsum = 0.0;
  Problem pr;
  for (int i = 0; i < in.n; ++i) {
    const WindowRange& r = in.ranges[i];
    const Vec3 diff = p - r.anchor;
    const double rho = diff.norm();
    if (rho < 1e-9) continue;
    Vec3 u = diff / rho;
    if (fixed_z) u.z() = 0.0;
    const double nu = (r.d - rho) / r.sigma;
    const double wc = loss.weight(nu);
    const double w = wc / (r.sigma * r.sigma);
    N += w * u * u.transpose();
    Jw.col(i) = w * u;
    ss += wc * nu * nu;
    wsum += wc;
    if (std::abs(nu) < 3.0) {
      ++s.inliers;
      bool seen = false;
      for (int j = 0; j < i; ++j)
        seen = seen || (in.ranges[j].anchor_index == r.anchor_index &&
                        std::abs((in.ranges[j].d - (p - in.ranges[j].anchor).norm()) / in.ranges[j].sigma) < 3.0);
      if (!seen) ++s.anchors;
      if (pr.n < kMaxAnchors && !seen) {
        pr.anchor[pr.n] = r.anchor;
        pr.d[pr.n++] = r.d;
      }
    }
  }
  N.diagonal() += Vec3(1.0 / (kPriorSigmaH * kPriorSigmaH), 1.0 / (kPriorSigmaH * kPriorSigmaH),
                       fixed_z ? 1e12 : 1.0 / (kPriorSigmaV * kPriorSigmaV));
  const Eigen::LDLT<Mat3> ldlt(N);
  if (ldlt.info() != Eigen::Success) return s;
  s.p = p;
  const double dof = std::max(wsum - (fixed_z ? 2.0 : 3.0), 1.0);
  s.scale = std::sqrt(std::max(ss / dof, 1.0));
  s.cov = ldlt.solve(Mat3::Identity()) * (s.scale * s.scale);
  if (fixed_z) {
    s.cov.row(2).setZero();
    s.cov.col(2).setZero();
  }
  for (int i = 0; i < in.n; ++i) s.G.col(i) = ldlt.solve(Vec3(Jw.col(i)));
  s.dop = dilution_of_precision(pr, fixed_z ? Dim::Two : Dim::Three, p);
  s.ok = s.p.allFinite() && s.cov.allFinite() && s.anchors >= (fixed_z ? 3 : 3);
  return s;
}

}  // namespace uwbfuse::fusion::multilateration
