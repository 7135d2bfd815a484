#pragma once
// The Kalman measurement update shared by every filter, fixed size: innovation covariance S, NIS
// and gate, gain by Cholesky substitution, and the Joseph-form covariance (valid for any gain,
// computed in its expanded form, exactly symmetric). N: state dimension, M: measurement's.
#include <Eigen/Cholesky>
#include <cmath>

namespace uwbfuse::fusion::core {

struct UpdateResult {
  bool accepted = false;
  double nis = 0.0;        // r^T S^-1 r (chi-square with M degrees of freedom if consistent)
  double log_det_s = 0.0;  // log det S, for likelihood comparisons between filters
};

// Chi-square quantiles used as gates (99.9 %): 1, 2, 3 degrees of freedom.
inline constexpr double kChi2_999[4] = {0.0, 10.828, 13.816, 16.266};
// The 99.9 % quantile for any dof >= 1: the table, then Wilson-Hilferty (1.4 % high at 4 dof,
// less above).
inline double chi2_999(int dof) {
  if (dof <= 3) return kChi2_999[dof < 1 ? 1 : dof];
  const double a = 2.0 / (9.0 * dof), z = 3.090232;
  const double c = 1.0 - a + z * std::sqrt(a);
  return dof * c * c * c;
}

namespace detail {

template <int N, int M>
bool gain_from(const Eigen::Matrix<double, M, 1>& r, double gate, UpdateResult& res,
               const Eigen::Matrix<double, N, M>& PHt, const Eigen::Matrix<double, M, M>& S,
               Eigen::Matrix<double, N, M>& K);

// What both update forms share: the innovation covariance S = H P H^T + R, the NIS and log det S
// (in `res`), the gate, and the gain K. False: S not positive definite, or the gate rejected r.
template <int N, int M>
bool gain(const Eigen::Matrix<double, N, N>& P, const Eigen::Matrix<double, M, 1>& r,
          const Eigen::Matrix<double, M, N>& H, const Eigen::Matrix<double, M, M>& R, double gate,
          UpdateResult& res, Eigen::Matrix<double, N, M>& PHt, Eigen::Matrix<double, M, M>& S,
          Eigen::Matrix<double, N, M>& K) {
  // Lazy products: at 16 x M x 16 (and M x 16 x M) Eigen's GEMM kernel costs more than the
  // arithmetic.
  PHt = P.lazyProduct(H.transpose());
  S = H.lazyProduct(PHt) + R;
  return gain_from(r, gate, res, PHt, S, K);
}

// gain() from P H^T and S already formed (by an update that knows H's structure).
template <int N, int M>
bool gain_from(const Eigen::Matrix<double, M, 1>& r, double gate, UpdateResult& res,
               const Eigen::Matrix<double, N, M>& PHt, const Eigen::Matrix<double, M, M>& S,
               Eigen::Matrix<double, N, M>& K) {
  const Eigen::LLT<Eigen::Matrix<double, M, M>> llt(S);
  if (llt.info() != Eigen::Success) return false;
  res.nis = r.dot(llt.solve(r));
  const auto L = llt.matrixL();
  for (int i = 0; i < M; ++i) res.log_det_s += 2.0 * std::log(L(i, i));
  if (!std::isfinite(res.nis) || (gate > 0.0 && res.nis > gate)) return false;
  // K^T = S^-1 PHt^T by substitution with L, row by row: llt.solve() on an M x N right-hand
  // side goes through Eigen's blocked triangular solver, sized for matrices far larger than M.
  Eigen::Matrix<double, M, N> X = PHt.transpose();
  for (int i = 0; i < M; ++i) {   // L Y = PHt^T
    for (int k = 0; k < i; ++k) X.row(i) -= L(i, k) * X.row(k);
    X.row(i) /= L(i, i);
  }
  for (int i = M - 1; i >= 0; --i) {   // L^T X = Y
    for (int k = i + 1; k < M; ++k) X.row(i) -= L(k, i) * X.row(k);
    X.row(i) /= L(i, i);
  }
  K = X.transpose();
  return true;
}

// Columns J .. J+w-1 (w = 4, or what is left) of P + K W^T + W K^T on and above the diagonal
// block only (rows 0 .. J+w-1), then the later columns; on the way back this block's rows below
// are mirrored from the rows the later columns formed. 4 columns: fixed-size blocks whose row
// counts stay whole SIMD packets, for 62 % of the full product's entries at N = 16.
template <int N, int M, int J>
void add_outer_pair_upper(Eigen::Matrix<double, N, N>& P, const Eigen::Matrix<double, N, M>& K,
                          const Eigen::Matrix<double, N, M>& W) {
  constexpr int w = N - J < 4 ? N - J : 4;
  constexpr int rows = J + w;
  P.template block<rows, w>(0, J).noalias() +=
      K.template topRows<rows>().lazyProduct(W.template middleRows<w>(J).transpose()) +
      W.template topRows<rows>().lazyProduct(K.template middleRows<w>(J).transpose());
  if constexpr (rows < N) {
    add_outer_pair_upper<N, M, rows>(P, K, W);
    P.template block<N - rows, w>(rows, J) = P.template block<w, N - rows>(J, rows).transpose();
  }
}

// Joseph form (I-KH) P (I-KH)^T + K R K^T, expanded: P - K PHt^T - PHt K^T + K S K^T, which is
// the same matrix for any gain K. With W = K S / 2 - PHt it is P + K W^T + W K^T: O(N^2 M)
// instead of two dense N x N products. Entry (i, j) adds K_i W_j + W_i K_j and (j, i) the same
// two products in the other order, the same sum in floating point: with P symmetric the result
// is exactly symmetric, so only the upper triangle (by column blocks) is formed and the lower
// one copied, the same bits as forming both. (Two lazy outer products in one expression, not
// KWt + KWt^T: reading an N x N temporary transposed defeats vectorisation.)
template <int N, int M>
void add_joseph_correction(Eigen::Matrix<double, N, N>& P, const Eigen::Matrix<double, N, M>& K,
                           const Eigen::Matrix<double, M, M>& S, const Eigen::Matrix<double, N, M>& PHt) {
  const Eigen::Matrix<double, N, M> W = 0.5 * (K * S) - PHt;
  add_outer_pair_upper<N, M, 0>(P, K, W);
}

}  // namespace detail

// The same update (NIS, gate, expanded Joseph form) for a plain state vector x of dimension N,
// corrected additively (no injection, no reset): the constant-velocity and range-only filters.
// gate <= 0 disables gating.
template <int N, int M>
UpdateResult linear_kalman_update(Eigen::Matrix<double, N, 1>& x, Eigen::Matrix<double, N, N>& P,
                                  const Eigen::Matrix<double, M, 1>& r, const Eigen::Matrix<double, M, N>& H,
                                  const Eigen::Matrix<double, M, M>& R, double gate) {
  UpdateResult res;
  Eigen::Matrix<double, N, M> PHt, K;
  Eigen::Matrix<double, M, M> S;
  if (!detail::gain(P, r, H, R, gate, res, PHt, S, K)) return res;
  x += K * r;
  detail::add_joseph_correction(P, K, S, PHt);
  res.accepted = true;
  return res;
}

}  // namespace uwbfuse::fusion::core
