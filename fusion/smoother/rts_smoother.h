#pragma once
// Fixed-interval Rauch-Tung-Striebel smoother, generic over the state space (fixed-size Eigen,
// dimension Model::kDim; never a hard-coded size).
//
// The forward filter records one Node per filter time k (an output epoch or any other time it
// applied a measurement): its predicted state at k (before the updates at k), the transition
// matrix from the previous node's filtered error to this node's predicted error (composed over
// every propagation step in between), and its filtered state at k. The backward pass
//
//   C_k  = P_k|k Phi_k+1^T P_k+1|k^-1
//   dx_k = C_k (x_k+1|N (-) x_k+1|k)          x_k|N = x_k|k (+) dx_k
//   P_k|N = P_k|k + C_k (P_k+1|N - P_k+1|k) C_k^T
//
// overwrites the filtered state with the smoothed one. The Model supplies (+) and (-): plain
// addition for a linear filter, inject / difference for an error-state filter (the smoothed
// error is taken relative to the filtered nominal state and injected into it; the frames of
// P_k+1|N and P_k+1|k differ by the small smoothed attitude correction, which, as usual for the
// error-state form, is neglected to first order).
//
// A node with `continues == false` starts a new chain (the filter was (re)initialised, reset,
// or a different filter took over): the node before it is the end of its chain and keeps its
// filtered value, exactly as the last node of the whole interval does.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <span>

namespace uwbfuse::fusion::smoother {

// A vector-space state: (+) and (-) are + and -.
template <int N>
struct LinearModel {
  static constexpr int kDim = N;
  using Point = Eigen::Matrix<double, N, 1>;
  using Vec = Eigen::Matrix<double, N, 1>;
  static Point retract(const Point& x, const Vec& dx) { return x + dx; }
  static Vec local(const Point& y, const Point& x) { return y - x; }
};

template <class Model>
struct RtsNode {
  static constexpr int kDim = Model::kDim;
  using Point = typename Model::Point;
  using Mat = Eigen::Matrix<double, kDim, kDim>;

  double t = 0.0;          // s
  bool continues = false;  // predicted/transition refer to the previous node's filtered state
  Point predicted{};       // x_k|k-1 (meaningful only if continues)
  Mat P_predicted = Mat::Identity();
  Mat transition = Mat::Identity();  // Phi_k: d(error at k, predicted) / d(error at k-1, filtered)
  Point filtered{};        // x_k|k on input, x_k|N after smooth()
  Mat P_filtered = Mat::Identity();
};

// Smooths the nodes in place (backward pass). Returns the number of links skipped because the
// predicted covariance was not positive definite or the gain not finite (those links are treated
// as chain ends, so a bad node can never spread NaN through the interval).
template <class Model>
int rts_smooth(std::span<RtsNode<Model>> nodes) {
  using Node = RtsNode<Model>;
  using Mat = typename Node::Mat;
  using Vec = Eigen::Matrix<double, Model::kDim, 1>;
  int skipped = 0;
  for (std::size_t i = nodes.size(); i-- > 1;) {
    const Node& next = nodes[i];
    Node& cur = nodes[i - 1];
    if (!next.continues) continue;
    // States a filter does not use (a bias slot no anchor has, a time offset not estimated) have
    // zero variance: a floor far below any used state's variance keeps the factorisation defined
    // without touching the others (their cross terms with those states are zero too).
    Mat Pp = next.P_predicted;
    Pp.diagonal().array() += 1e-18;
    const Eigen::LDLT<Mat> ldlt(Pp);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) {
      ++skipped;
      continue;
    }
    // C^T = P_pred^-1 (Phi P_filt), both covariances symmetric.
    const Mat C = ldlt.solve(next.transition * cur.P_filtered).transpose();
    if (!C.allFinite()) {
      ++skipped;
      continue;
    }
    const Vec dx = C * Model::local(next.filtered, next.predicted);
    cur.filtered = Model::retract(cur.filtered, dx);
    Mat P = cur.P_filtered + C * (next.P_filtered - next.P_predicted) * C.transpose();
    cur.P_filtered = 0.5 * (P + P.transpose());
  }
  return skipped;
}

}  // namespace uwbfuse::fusion::smoother
