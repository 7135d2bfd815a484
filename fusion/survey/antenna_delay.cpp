#include "fusion/survey/antenna_delay.h"

#include <Eigen/Dense>
#include <cmath>

#include "fusion/survey/pair_statistics.h"

namespace uwbfuse::fusion::survey {

AnchorDelayResult calibrate_anchor_delays(const SurveyInput& in, const std::vector<Vec3>& positions,
                                          const SurveyOptions& opt) {
  AnchorDelayResult out;
  const int n = static_cast<int>(in.ids.size());
  if (static_cast<int>(positions.size()) != n) {
    out.verdict = "internal: one known position per anchor is needed";
    return out;
  }
  out.pairs = pair_statistics(in, opt);
  std::vector<const PairResult*> used;
  for (const PairResult& p : out.pairs)
    if (p.used) used.push_back(&p);
  const int m = static_cast<int>(used.size());
  if (n < 3 || m < n) {
    out.verdict = std::to_string(m) + " measured pair(s) for " + std::to_string(n) +
                  " anchors: each anchor's delay needs at least as many pairs as anchors, among three or more "
                  "anchors that range each other (a triangle); record longer or with the anchors in each other's reach";
    return out;
  }
  // m_ij - |a_i - a_j| = delta_i + delta_j, weighted by 1 / sigma_ij and a Cauchy weight
  // (iterated to convergence from equal weights).
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, n);
  Eigen::VectorXd b(m), w = Eigen::VectorXd::Ones(m), sig(m);
  for (int e = 0; e < m; ++e) {
    A(e, used[e]->i) = A(e, used[e]->j) = 1.0;
    b(e) = used[e]->median_m - (positions[used[e]->i] - positions[used[e]->j]).norm();
    sig(e) = used[e]->sigma_m;
  }
  Eigen::VectorXd delta = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd N;
  for (int it = 0; it < 50; ++it) {
    const Eigen::VectorXd wt = w.cwiseQuotient(sig.cwiseAbs2());
    N = A.transpose() * wt.asDiagonal() * A;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(N);
    if (es.eigenvalues().minCoeff() <= 1e-9 * es.eigenvalues().maxCoeff()) {
      out.verdict =
          "the measured pairs do not separate the anchors' delays (every cycle of pairs has an even length, e.g. "
          "four anchors ranged only around a square): add a diagonal pair, or any three anchors ranging each other";
      return out;
    }
    const Eigen::VectorXd next = N.ldlt().solve(A.transpose() * wt.asDiagonal() * b);
    const double step = (next - delta).cwiseAbs().maxCoeff();
    delta = next;
    const Eigen::VectorXd r = (b - A * delta).cwiseQuotient(sig);
    for (int e = 0; e < m; ++e) w(e) = cauchy_weight(r(e), opt.cauchy_scale);
    if (step < 1e-7 && it > 0) break;
  }
  const Eigen::VectorXd r = (b - A * delta).cwiseQuotient(sig);
  double chi2 = 0.0;
  for (int e = 0; e < m; ++e) chi2 += w(e) * r(e) * r(e);
  const double scale = m > n ? std::max(1.0, chi2 / (m - n)) : 1.0;
  const Eigen::MatrixXd C = N.inverse() * scale;
  out.anchor.resize(n);
  for (int k = 0; k < n; ++k) out.anchor[k] = {delta(k), std::sqrt(std::max(C(k, k), 0.0))};
  if (m == n) out.warnings.push_back("as many pairs as anchors: the delays fit the ranges exactly, nothing checks them");
  double ss = 0.0;
  for (PairResult& p : out.pairs) {
    p.fitted_m = (positions[p.i] - positions[p.j]).norm() + delta(p.i) + delta(p.j);
    p.residual_m = p.count > 0 ? p.median_m - p.fitted_m : 0.0;
    if (!p.used) continue;
    p.weight = cauchy_weight(p.residual_m / p.sigma_m, opt.cauchy_scale);
    ss += p.residual_m * p.residual_m;
    if (p.weight < 0.3)
      out.warnings.push_back("pair " + pair_name(in.ids, p.i, p.j) + ": residual " +
                             std::to_string(std::round(p.residual_m * 1000.0) / 10.0) +
                             " cm, down-weighted (NLOS, or the layout is off there)");
  }
  out.rms_residual_m = std::sqrt(ss / m);
  out.ok = true;
  return out;
}

TagDelayResult calibrate_tag_delay(const Vec3& point, const std::vector<Vec3>& positions,
                                   const std::vector<double>& anchor_delta_m,
                                   const std::vector<std::vector<double>>& ranges, const SurveyOptions& opt) {
  TagDelayResult out;
  const std::size_t n = positions.size();
  out.residual_bias_m.assign(n, 0.0);
  out.count.assign(n, 0);
  // Per anchor: the median excess over the known distance and the anchor's own delay.
  std::vector<double> excess, sigma;
  std::vector<std::size_t> which;
  for (std::size_t k = 0; k < n && k < ranges.size(); ++k) {
    const RobustLocation l = robust_location(ranges[k], opt.sigma_floor_m);
    out.count[k] = l.count;
    if (l.count < opt.min_samples) continue;
    const double dk = k < anchor_delta_m.size() ? anchor_delta_m[k] : 0.0;
    excess.push_back(l.median - (point - positions[k]).norm() - dk);
    sigma.push_back(l.sigma);
    which.push_back(k);
  }
  if (excess.size() < 2) {
    out.verdict = "the tag ranged " + std::to_string(excess.size()) + " anchor(s) " + std::to_string(opt.min_samples) +
                  " times or more from the point: at least two are needed (more to see per-anchor biases); keep it "
                  "still there longer, in reach of more anchors";
    return out;
  }
  // The tag's delay is common to every anchor: the median of the excesses, robust to one
  // anchor in NLOS; its sigma from their spread, at least what the anchors' own medians allow
  // (the sigma of their mean).
  double var_floor = 0.0;
  for (const double s : sigma) var_floor += s * s;
  const RobustLocation tag = robust_location(excess, std::sqrt(var_floor) / static_cast<double>(excess.size()));
  out.tag = {tag.median, tag.sigma};
  for (std::size_t e = 0; e < excess.size(); ++e) out.residual_bias_m[which[e]] = excess[e] - tag.median;
  out.ok = true;
  return out;
}

}  // namespace uwbfuse::fusion::survey
