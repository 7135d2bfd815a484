#include "fusion/survey/anchor_survey.h"

#include "fusion/survey/pair_statistics.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace uwbfuse::fusion::survey {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMaxSigmaM = 0.5;  // m: a coordinate less certain than this is not determined


// The free parameters: anchor 1's x; x, y of anchors 2..n-1; z of anchors without a given
// height (all but anchor 0 when none is given: heights then relative to it); the common bias.
struct Layout {
  std::vector<int> x, y, z;  // parameter index per anchor, -1 when fixed
  int bias = -1;
  int count = 0;
};

Layout make_layout(int n, const std::vector<bool>& z_free, bool bias) {
  Layout L;
  L.x.assign(n, -1);
  L.y.assign(n, -1);
  L.z.assign(n, -1);
  for (int k = 1; k < n; ++k) L.x[k] = L.count++;
  for (int k = 2; k < n; ++k) L.y[k] = L.count++;
  for (int k = 0; k < n; ++k)
    if (z_free[k]) L.z[k] = L.count++;
  if (bias) L.bias = L.count++;
  return L;
}

struct UsedPair {
  int i, j;
  double m, sigma;  // median (m) and its sigma (m)
};

// Residuals r = (median - |a_i - a_j| - bias) / sigma and their Jacobian d r / d theta.
void residuals(const std::vector<UsedPair>& pairs, const std::vector<Vec3>& a, double bias, const Layout& L,
               VectorXd& r, MatrixXd& J) {
  const int m = static_cast<int>(pairs.size());
  r.resize(m);
  J.setZero(m, L.count);
  for (int e = 0; e < m; ++e) {
    const UsedPair& p = pairs[e];
    const Vec3 d = a[p.i] - a[p.j];
    const double rho = std::max(d.norm(), 1e-9);
    r(e) = (p.m - rho - bias) / p.sigma;
    const Vec3 u = d / rho;  // d rho / d a_i; d rho / d a_j = -u
    for (int c = 0; c < 3; ++c) {
      const std::vector<int>& col = c == 0 ? L.x : (c == 1 ? L.y : L.z);
      if (col[p.i] >= 0) J(e, col[p.i]) -= u(c) / p.sigma;
      if (col[p.j] >= 0) J(e, col[p.j]) += u(c) / p.sigma;
    }
    if (L.bias >= 0) J(e, L.bias) = -1.0 / p.sigma;
  }
}

void apply_step(std::vector<Vec3>& a, double& bias, const Layout& L, const VectorXd& dx) {
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (L.x[k] >= 0) a[k].x() += dx(L.x[k]);
    if (L.y[k] >= 0) a[k].y() += dx(L.y[k]);
    if (L.z[k] >= 0) a[k].z() += dx(L.z[k]);
  }
  if (L.bias >= 0) bias += dx(L.bias);
}

// The survey's frame: anchor 0 at x = y = 0, anchor 1 on +x, anchor 2 at y >= 0.
void to_frame(std::vector<Vec3>& a) {
  const Vec3 o(a[0].x(), a[0].y(), 0.0);
  for (Vec3& p : a) p -= o;
  const double ang = std::atan2(a[1].y(), a[1].x());
  const double c = std::cos(-ang), s = std::sin(-ang);
  for (Vec3& p : a) p = Vec3(c * p.x() - s * p.y(), s * p.x() + c * p.y(), p.z());
  a[1].y() = 0.0;
  if (a.size() > 2 && a[2].y() < 0.0)
    for (Vec3& p : a) p.y() = -p.y();
}

// Horizontal distances for the closed-form start: a pair's median with the given (or assumed)
// height difference taken out; pairs never measured get the shortest path through measured ones
// (an upper bound, enough for a start).
MatrixXd horizontal_distances(int n, const std::vector<UsedPair>& pairs, const std::vector<double>& z0) {
  MatrixXd D = MatrixXd::Constant(n, n, kInf);
  for (int k = 0; k < n; ++k) D(k, k) = 0.0;
  for (const UsedPair& p : pairs) {
    const double dz = z0[p.i] - z0[p.j];
    const double h = std::sqrt(std::max(p.m * p.m - dz * dz, 0.0));
    D(p.i, p.j) = D(p.j, p.i) = h;
  }
  for (int k = 0; k < n; ++k)  // Floyd-Warshall
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) D(i, j) = std::min(D(i, j), D(i, k) + D(k, j));
  return D;
}

// Classical MDS in the plane: B = -1/2 J D^2 J, coordinates from its two largest eigenpairs.
std::vector<Vec3> classical_mds(const MatrixXd& D, const std::vector<double>& z0) {
  const int n = static_cast<int>(D.rows());
  const MatrixXd Jc = MatrixXd::Identity(n, n) - MatrixXd::Constant(n, n, 1.0 / n);
  const MatrixXd B = -0.5 * Jc * D.cwiseAbs2() * Jc;
  const Eigen::SelfAdjointEigenSolver<MatrixXd> es(B);
  std::vector<Vec3> a(n);
  const VectorXd& ev = es.eigenvalues();  // ascending
  for (int k = 0; k < n; ++k) {
    const double x = std::sqrt(std::max(ev(n - 1), 0.0)) * es.eigenvectors()(k, n - 1);
    const double y = n >= 2 ? std::sqrt(std::max(ev(n - 2), 0.0)) * es.eigenvectors()(k, n - 2) : 0.0;
    a[k] = Vec3(x, y, z0[k]);
  }
  return a;
}

// The largest extent over the smallest of the horizontal layout (principal axes).
double flatness(const std::vector<Vec3>& a) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const Vec3& p : a) c += p.head<2>();
  c /= static_cast<double>(a.size());
  Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
  for (const Vec3& p : a) S += (p.head<2>() - c) * (p.head<2>() - c).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(S);
  const double hi = std::max(es.eigenvalues()(1), 0.0), lo = std::max(es.eigenvalues()(0), 0.0);
  return hi > 0.0 ? std::sqrt(lo / hi) : 0.0;
}

}  // namespace

SurveyResult survey_anchors(const SurveyInput& in, const SurveyOptions& opt) {
  SurveyResult out;
  const int n = static_cast<int>(in.ids.size());
  auto fail = [&out](std::string why) {
    out.ok = false;
    out.verdict = std::move(why);
    return out;
  };
  if (n < 3)
    return fail("only " + std::to_string(n) +
                " anchor(s) in the anchor-to-anchor ranges: a survey needs at least three (four or more "
                "to estimate a range bias and to reject NLOS pairs)");
  if (in.height.size() != in.ids.size()) return fail("internal: one height entry per anchor is needed");

  // Per pair: both orders merged, then robust statistics.
  out.pairs = pair_statistics(in, opt);
  std::vector<UsedPair> used;
  std::vector<int> degree(n, 0);
  std::vector<std::vector<bool>> measured(n, std::vector<bool>(n, false));
  for (const PairResult& pr : out.pairs) {
    measured[pr.i][pr.j] = true;
    if (pr.used) {
      used.push_back({pr.i, pr.j, pr.median_m, pr.sigma_m});
      ++degree[pr.i];
      ++degree[pr.j];
    } else {
      out.warnings.push_back("pair " + pair_name(in.ids, pr.i, pr.j) + ": only " + std::to_string(pr.count) +
                             " range(s), fewer than " + std::to_string(opt.min_samples) + ": not used");
    }
  }
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (!measured[i][j]) out.warnings.push_back("pair " + pair_name(in.ids, i, j) + ": never measured");

  // Connected?
  {
    std::vector<int> comp(n, -1);
    std::vector<int> stack{0};
    comp[0] = 0;
    while (!stack.empty()) {
      const int k = stack.back();
      stack.pop_back();
      for (const UsedPair& p : used) {
        const int o = p.i == k ? p.j : (p.j == k ? p.i : -1);
        if (o >= 0 && comp[o] < 0) {
          comp[o] = 0;
          stack.push_back(o);
        }
      }
    }
    std::string cut;
    for (int k = 0; k < n; ++k)
      if (comp[k] < 0) cut += (cut.empty() ? "" : ", ") + in.ids[k];
    if (!cut.empty())
      return fail("the anchor-to-anchor ranges do not connect " + cut + " to " + in.ids[0] +
                  ": no chain of measured pairs links them, so their place is unknown; let those anchors range "
                  "the others (line of sight, within reach) and record again");
  }

  // Heights: given ones fixed; the others free (all but the first when none is given).
  std::vector<bool> z_free(n);
  std::vector<double> z0(n, 0.0);
  double known_sum = 0.0;
  int known = 0;
  for (int k = 0; k < n; ++k)
    if (in.height[k]) {
      known_sum += *in.height[k];
      ++known;
    }
  for (int k = 0; k < n; ++k) {
    z_free[k] = !in.height[k] && (known > 0 || k > 0);
    z0[k] = in.height[k] ? *in.height[k] : (known > 0 ? known_sum / known : 0.0);
  }
  if (known == 0) out.warnings.push_back("no heights given: z is relative to " + in.ids[0] + " (at z = 0)");

  // Enough pairs per anchor for its free coordinates (in the plane, an anchor beyond the third
  // with only two pairs could sit at either of two mirror points).
  for (int k = 0; k < n; ++k) {
    const int need = (k == 0 ? 1 : (k == 1 ? 1 : (k == 2 ? 2 : 3))) + (z_free[k] && k > 0 ? 1 : 0);
    if (degree[k] < need)
      return fail("anchor " + in.ids[k] + " has " + std::to_string(degree[k]) + " measured pair(s); its place needs " +
                  std::to_string(need) + " (pairs to anchors in different directions" +
                  (z_free[k] ? ", one more for its height: or give it with --height " + in.ids[k] + "=Z" : "") +
                  "); record longer or with more anchors in its reach");
  }

  const int free_coords = make_layout(n, z_free, false).count;
  const bool bias = opt.estimate_bias && static_cast<int>(used.size()) > free_coords;
  if (opt.estimate_bias && !bias)
    out.warnings.push_back("the common range bias is not estimated (fixed at 0 m): " + std::to_string(used.size()) +
                           " pairs leave no redundancy over " + std::to_string(free_coords) +
                           " coordinates; with more anchors it is");
  const Layout L = make_layout(n, z_free, bias);

  // Closed-form start, in the frame.
  std::vector<Vec3> a = classical_mds(horizontal_distances(n, used, z0), z0);
  to_frame(a);
  double beta = 0.0;

  if (flatness(a) < opt.collinear_ratio)
    return fail("the anchors are (nearly) on a line (their spread across it is " +
                std::to_string(static_cast<int>(std::round(100.0 * flatness(a)))) +
                " % of their spread along it): ranges between them cannot place them across the line; add an "
                "anchor off the line or measure the layout by hand");

  // Robust Gauss-Newton (Cauchy weights, Levenberg damping when a step does not reduce the cost).
  VectorXd r, w(used.size());
  MatrixXd J;
  const double c2 = opt.cauchy_scale * opt.cauchy_scale;
  // The Cauchy loss of a trial step: residuals only (a rejected step needs no Jacobian).
  auto cost = [&](const std::vector<Vec3>& pos, double b) {
    double s = 0.0;
    for (const UsedPair& p : used) {
      const double re = (p.m - (pos[p.i] - pos[p.j]).norm() - b) / p.sigma;
      s += 0.5 * c2 * std::log1p(re * re / c2);
    }
    return s;
  };
  double lambda = 1e-6;
  double current = cost(a, beta);
  int it = 0;
  for (; it < opt.max_iterations; ++it) {
    residuals(used, a, beta, L, r, J);
    for (int e = 0; e < r.size(); ++e) w(e) = 1.0 / (1.0 + r(e) * r(e) / c2);
    const MatrixXd N = J.transpose() * w.asDiagonal() * J;
    const VectorXd g = J.transpose() * (w.asDiagonal() * r);
    bool improved = false;
    VectorXd dx;
    for (int tries = 0; tries < 12; ++tries) {
      MatrixXd Nd = N;
      Nd.diagonal() += lambda * N.diagonal().cwiseMax(1e-12);
      dx = -Nd.ldlt().solve(g);  // r decreases along -J: the step is -(J^T W J)^-1 J^T W r
      std::vector<Vec3> a1 = a;
      double b1 = beta;
      apply_step(a1, b1, L, dx);
      const double c1 = cost(a1, b1);
      if (c1 <= current) {
        a = a1;
        beta = b1;
        current = c1;
        lambda = std::max(lambda / 10.0, 1e-9);
        improved = true;
        break;
      }
      lambda *= 10.0;
    }
    if (!improved || dx.cwiseAbs().maxCoeff() < 1e-7) break;
  }
  out.iterations = it + 1;
  if (a.size() > 2 && a[2].y() < 0.0)
    for (Vec3& p : a) p.y() = -p.y();

  // Covariance of the free coordinates at the solution, scaled up by the fit when the pairs
  // disagree more than their sigmas say.
  residuals(used, a, beta, L, r, J);
  double chi2 = 0.0;
  for (int e = 0; e < r.size(); ++e) {
    w(e) = 1.0 / (1.0 + r(e) * r(e) / c2);
    chi2 += w(e) * r(e) * r(e);
  }
  const MatrixXd N = J.transpose() * w.asDiagonal() * J;
  const int dof = static_cast<int>(used.size()) - L.count;
  const double scale = dof > 0 ? std::max(1.0, chi2 / dof) : 1.0;
  const Eigen::SelfAdjointEigenSolver<MatrixXd> es(N);
  const double emax = es.eigenvalues().maxCoeff();
  MatrixXd C = MatrixXd::Zero(L.count, L.count);
  bool determined = es.eigenvalues().minCoeff() > 1e-12 * std::max(emax, 1e-300);
  if (determined) C = es.eigenvectors() * es.eigenvalues().cwiseInverse().asDiagonal() * es.eigenvectors().transpose() * scale;

  out.position = a;
  out.sigma.assign(n, Vec3::Zero());
  out.z_estimated = z_free;
  std::string vague;
  for (int k = 0; k < n; ++k) {
    for (int c = 0; c < 3; ++c) {
      const std::vector<int>& col = c == 0 ? L.x : (c == 1 ? L.y : L.z);
      if (col[k] >= 0) out.sigma[k](c) = std::sqrt(std::max(C(col[k], col[k]), 0.0));
    }
    if (!determined || out.sigma[k].maxCoeff() > kMaxSigmaM) vague += (vague.empty() ? "" : ", ") + in.ids[k];
  }
  out.bias_estimated = bias;
  out.bias_m = beta;
  out.bias_sigma_m = bias ? std::sqrt(std::max(C(L.bias, L.bias), 0.0)) : 0.0;

  // Every pair's fit, used or not.
  double ss = 0.0;
  int e = 0;
  for (PairResult& pr : out.pairs) {
    pr.fitted_m = (a[pr.i] - a[pr.j]).norm() + beta;
    pr.residual_m = pr.count > 0 ? pr.median_m - pr.fitted_m : 0.0;
    if (pr.used) {
      const double rr = pr.residual_m / pr.sigma_m;
      pr.weight = cauchy_weight(rr, opt.cauchy_scale);
      ss += pr.residual_m * pr.residual_m;
      ++e;
      if (pr.weight < 0.3) {
        std::ostringstream msg;
        msg.precision(3);
        msg << "pair " << pair_name(in.ids, pr.i, pr.j) << ": residual " << std::showpos << pr.residual_m << std::noshowpos
            << " m (" << std::fixed << std::abs(rr) << " sigma), down-weighted as NLOS or a moved anchor";
        out.warnings.push_back(msg.str());
      }
    }
  }
  out.rms_residual_m = e > 0 ? std::sqrt(ss / e) : 0.0;

  if (!vague.empty()) {
    std::string why = "the layout of " + vague + " is not determined by the measured pairs (1-sigma above " +
                      std::to_string(static_cast<int>(kMaxSigmaM * 100)) + " cm";
    bool any_z = false;
    for (int k = 0; k < n; ++k) any_z = any_z || z_free[k];
    why += any_z ? "; heights that are not given are often the cause: give them with --height ID=Z)"
                 : "; the anchors are close to a line or a pair is missing: add pairs or anchors)";
    out.ok = false;
    out.verdict = why;
    return out;
  }
  out.ok = true;
  return out;
}

}  // namespace uwbfuse::fusion::survey
