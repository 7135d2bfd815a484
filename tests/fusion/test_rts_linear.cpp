// The generic RTS smoother against an independent answer: for a linear-Gaussian model the
// smoothed means and covariances over the whole interval equal the batch solution of the
// information form (normal equations of the weighted least-squares problem over every state at
// once), to 1e-9. Also: smoothed covariance <= filtered, last node == filter, chain breaks.
#include <catch2/catch.hpp>
#include <Eigen/Dense>
#include <random>
#include <vector>

#include "fusion/smoother/rts_smoother.h"

using namespace uwbfuse::fusion::smoother;

namespace {

using Model = LinearModel<2>;  // 1D constant velocity: [position m, velocity m/s]
using Node = RtsNode<Model>;
using V2 = Eigen::Vector2d;
using M2 = Eigen::Matrix2d;

struct Problem {
  double dt = 0.05;        // s, one propagation step
  int steps_per_node = 3;  // propagation steps composed between two nodes (as the IMU filter does)
  double q = 0.5;          // m^2/s^3, white-acceleration density
  double r = 0.04;         // m^2, position measurement variance
  V2 m0 = V2(0.3, -0.2);   // prior mean
  M2 P0 = (M2() << 1.0, 0.1, 0.1, 0.5).finished();
  int n = 40;              // nodes
  std::vector<double> z;   // measurement per node (NaN: none at this node)

  M2 F() const { return (M2() << 1.0, dt, 0.0, 1.0).finished(); }
  M2 Q() const { return (M2() << q * dt * dt * dt / 3, q * dt * dt / 2, q * dt * dt / 2, q * dt).finished(); }
  // The model between two nodes: steps_per_node steps composed.
  M2 F_node() const {
    M2 f = M2::Identity();
    for (int i = 0; i < steps_per_node; ++i) f = F() * f;
    return f;
  }
  M2 Q_node() const {
    M2 Qn = M2::Zero();
    for (int i = 0; i < steps_per_node; ++i) Qn = F() * Qn * F().transpose() + Q();
    return Qn;
  }
};

Problem make_problem(unsigned seed) {
  Problem p;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  V2 x(0.0, 0.5);
  for (int k = 0; k < p.n; ++k) {
    if (k > 0) x = p.F_node() * x + V2(0.0, 0.2 * g(rng));
    // Some nodes carry no measurement (a pure prediction node is a valid node too).
    p.z.push_back(k % 7 == 5 ? std::numeric_limits<double>::quiet_NaN() : x(0) + 0.2 * g(rng));
  }
  return p;
}

// The forward Kalman filter, propagated step by step, recording one node per measurement time.
std::vector<Node> forward(const Problem& p) {
  std::vector<Node> nodes;
  V2 x = p.m0;
  M2 P = p.P0;
  for (int k = 0; k < p.n; ++k) {
    Node nd;
    nd.t = k * p.dt * p.steps_per_node;
    nd.continues = k > 0;
    M2 phi = M2::Identity();
    if (k > 0)
      for (int i = 0; i < p.steps_per_node; ++i) {
        x = p.F() * x;
        P = p.F() * P * p.F().transpose() + p.Q();
        phi = p.F() * phi;
      }
    nd.predicted = x;
    nd.P_predicted = P;
    nd.transition = phi;
    if (!std::isnan(p.z[k])) {
      const Eigen::RowVector2d H(1.0, 0.0);
      const double S = H * P * H.transpose() + p.r;
      const V2 K = P * H.transpose() / S;
      x += K * (p.z[k] - x(0));
      P = (M2::Identity() - K * H) * P;
      P = 0.5 * (P + P.transpose());
    }
    nd.filtered = x;
    nd.P_filtered = P;
    nodes.push_back(nd);
  }
  return nodes;
}

// Batch answer: minimise |x0 - m0|^2_P0^-1 + sum |x_k - F x_k-1|^2_Q^-1 + sum (z_k - x_k)^2 / r
// over all 2n unknowns at once; the posterior mean solves the normal equations and the
// posterior covariance is the inverse of the information matrix.
struct Batch {
  Eigen::VectorXd mean;
  Eigen::MatrixXd cov;
};

Batch batch(const Problem& p) {
  const int N = 2 * p.n;
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(N, N);
  Eigen::VectorXd eta = Eigen::VectorXd::Zero(N);
  const M2 P0i = p.P0.inverse();
  L.block<2, 2>(0, 0) += P0i;
  eta.segment<2>(0) += P0i * p.m0;
  const M2 F = p.F_node();
  const M2 Qi = p.Q_node().inverse();
  for (int k = 1; k < p.n; ++k) {
    // residual x_k - F x_k-1 with design [-F I] on (x_k-1, x_k)
    Eigen::Matrix<double, 2, 4> A;
    A << -F, M2::Identity();
    L.block<4, 4>(2 * (k - 1), 2 * (k - 1)) += A.transpose() * Qi * A;
  }
  for (int k = 0; k < p.n; ++k) {
    if (std::isnan(p.z[k])) continue;
    L(2 * k, 2 * k) += 1.0 / p.r;
    eta(2 * k) += p.z[k] / p.r;
  }
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(L);
  return {ldlt.solve(eta), ldlt.solve(Eigen::MatrixXd::Identity(N, N))};
}

}  // namespace

TEST_CASE("RTS on a linear-Gaussian model equals the batch information-form solution", "[rts]") {
  for (unsigned seed : {1u, 2u, 3u}) {
    const Problem p = make_problem(seed);
    std::vector<Node> nodes = forward(p);
    const Batch b = batch(p);
    // Before smoothing only the last node agrees with the batch (the filter has seen everything
    // only there): an independent check that the batch and the filter are the same model.
    CHECK((nodes.back().filtered - b.mean.tail<2>()).norm() < 1e-9);
    CHECK((nodes.front().filtered - b.mean.head<2>()).norm() > 1e-3);
    REQUIRE(rts_smooth<Model>(nodes) == 0);
    double worst_mean = 0.0, worst_cov = 0.0;
    for (int k = 0; k < p.n; ++k) {
      worst_mean = std::max(worst_mean, (nodes[k].filtered - b.mean.segment<2>(2 * k)).cwiseAbs().maxCoeff());
      worst_cov = std::max(worst_cov,
                           (nodes[k].P_filtered - b.cov.block<2, 2>(2 * k, 2 * k)).cwiseAbs().maxCoeff());
    }
    INFO("seed " << seed << ": worst mean difference " << worst_mean << " (m, m/s), covariance "
                 << worst_cov);
    CHECK(worst_mean < 1e-9);
    CHECK(worst_cov < 1e-9);
  }
}

TEST_CASE("RTS: smoothed covariance <= filtered (PSD difference), last node equals the filter", "[rts]") {
  const Problem p = make_problem(7);
  const std::vector<Node> filt = forward(p);
  std::vector<Node> smooth = filt;
  rts_smooth<Model>(smooth);
  for (int k = 0; k < p.n; ++k) {
    const Eigen::SelfAdjointEigenSolver<M2> es(filt[k].P_filtered - smooth[k].P_filtered);
    CHECK(es.eigenvalues().minCoeff() > -1e-12);
  }
  // Strictly better somewhere inside: the smoother uses the future.
  CHECK(smooth[p.n / 2].P_filtered(0, 0) < 0.9 * filt[p.n / 2].P_filtered(0, 0));
  CHECK(smooth.back().filtered == filt.back().filtered);
  CHECK(smooth.back().P_filtered == filt.back().P_filtered);
}

TEST_CASE("RTS: a chain break smooths each chain on its own", "[rts]") {
  const Problem a = make_problem(11), b = make_problem(12);
  std::vector<Node> na = forward(a), nb = forward(b);
  std::vector<Node> joined = na;
  joined.insert(joined.end(), nb.begin(), nb.end());  // nb.front().continues is false
  rts_smooth<Model>(na);
  rts_smooth<Model>(nb);
  rts_smooth<Model>(joined);
  for (std::size_t k = 0; k < na.size(); ++k) CHECK(joined[k].filtered == na[k].filtered);
  for (std::size_t k = 0; k < nb.size(); ++k) CHECK(joined[na.size() + k].filtered == nb[k].filtered);
}

TEST_CASE("RTS: a non-positive-definite prediction is skipped, not spread", "[rts]") {
  const Problem p = make_problem(5);
  std::vector<Node> nodes = forward(p);
  const std::vector<Node> filt = nodes;
  nodes[10].P_predicted = M2::Zero();
  nodes[10].P_predicted(0, 0) = -1.0;
  CHECK(rts_smooth<Model>(nodes) == 1);
  CHECK(nodes[9].filtered == filt[9].filtered);  // the link into node 10 was not used
  for (const Node& n : nodes) CHECK(n.filtered.allFinite());
  CHECK(nodes[5].filtered != filt[5].filtered);  // the rest is still smoothed
}
