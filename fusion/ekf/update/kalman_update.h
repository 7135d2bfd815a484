#pragma once
// One EKF measurement update on the error state, fixed size M: innovation covariance, NIS
// gate, Joseph-form covariance (valid for a sub-optimal gain too; computed in its expanded
// form), injection of the correction and the reset Jacobian of the attitude error.
#include <Eigen/Cholesky>
#include <cmath>

#include "fusion/ekf/state.h"

namespace uwbfuse::fusion::ekf {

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
// KWt + KWt^T: reading an N x N temporary transposed defeats vectorisation, 3.7x the
// instructions at N = 16, callgrind.)
template <int N, int M>
void add_joseph_correction(Eigen::Matrix<double, N, N>& P, const Eigen::Matrix<double, N, M>& K,
                           const Eigen::Matrix<double, M, M>& S, const Eigen::Matrix<double, N, M>& PHt) {
  const Eigen::Matrix<double, N, M> W = 0.5 * (K * S) - PHt;
  add_outer_pair_upper<N, M, 0>(P, K, W);
}

// The 16-state update once P H^T and S are formed: gain, Joseph form, injection, reset.
template <int M>
UpdateResult correct(State& s, const Eigen::Matrix<double, M, 1>& r, const Eigen::Matrix<double, kErr, M>& PHt,
                     const Eigen::Matrix<double, M, M>& S, double gate) {
  UpdateResult res;
  Eigen::Matrix<double, kErr, M> K;
  if (!gain_from(r, gate, res, PHt, S, K)) return res;
  const ErrVec dx = K * r;
  add_joseph_correction(s.P, K, S, PHt);
  inject(s.x, dx);
  // Reset: the attitude error is now measured from the corrected q (first order):
  // P = G P G^T with G = I except its attitude block; only those rows and columns change (the
  // other errors, the range offset c among them, are additive: their reset is the identity).
  // P is exactly symmetric here (the Joseph correction keeps it so), so the attitude columns are
  // the new attitude rows transposed, and only the attitude block Gth P Gth^T, whose two
  // triangles are rounded differently, needs symmetrizing: no pass over all of P.
  const Mat3 Gth = Mat3::Identity() - 0.5 * skew(dx.segment<3>(kTh));
  const Eigen::Matrix<double, 3, kErr> rows = Gth.lazyProduct(s.P.template middleRows<3>(kTh));
  const Mat3 block = rows.template middleCols<3>(kTh).lazyProduct(Gth.transpose());
  s.P.template middleRows<3>(kTh) = rows;
  s.P.template middleCols<3>(kTh) = rows.transpose();
  s.P.template block<3, 3>(kTh, kTh) = 0.5 * (block + block.transpose());
  res.accepted = true;
  return res;
}

}  // namespace detail

// The same update on the state augmented with the per-anchor range biases (State::bias, n > 0):
// H = [H Hb], on the augmented covariance [P cross; cross^T Pb] (kAug = 24, fixed size; slots
// k >= n have zero rows and columns, so they stay zero). Every update of a filter with biases
// must come here, even one that does not see them (Hb = 0): it still corrects b through their
// correlation with the state and must shrink the cross block with P (kalman_update does that).
// gate <= 0 disables gating. Defined in kalman_update_augmented.cpp for M = 1, 2, 3: in its own
// translation unit, because Eigen's solver kernels instantiated for 24 states next to the 16-state
// ones cost the 16-state update 5 % more instructions (GCC can no longer specialise them).
template <int M>
UpdateResult kalman_update_augmented(State& s, const Eigen::Matrix<double, M, 1>& r,
                                     const Eigen::Matrix<double, M, kErr>& H,
                                     const Eigen::Matrix<double, M, kMaxAnchors>& Hb,
                                     const Eigen::Matrix<double, M, M>& R, double gate);

// gate <= 0 disables gating.
template <int M>
UpdateResult kalman_update(State& s, const Eigen::Matrix<double, M, 1>& r,
                           const Eigen::Matrix<double, M, kErr>& H,
                           const Eigen::Matrix<double, M, M>& R, double gate) {
  if (s.bias.n > 0) return kalman_update_augmented<M>(s, r, H, Eigen::Matrix<double, M, kMaxAnchors>::Zero(), R, gate);
  // Lazy products: see detail::gain.
  const Eigen::Matrix<double, kErr, M> PHt = s.P.lazyProduct(H.transpose());
  const Eigen::Matrix<double, M, M> S = H.lazyProduct(PHt) + R;
  return detail::correct<M>(s, r, PHt, S, gate);
}

// kalman_update for H = [0 I 0], I (M x M) at error state `first`: the measurement is M error
// states themselves (v = 0, the gyro bias). P H^T is then P's columns and S their rows plus R,
// picked instead of multiplied: the dense products' sums only add exact zeros to them, so the
// result is kalman_update's.
template <int M>
UpdateResult kalman_update_states(State& s, const Eigen::Matrix<double, M, 1>& r, int first,
                                  const Eigen::Matrix<double, M, M>& R, double gate) {
  if (s.bias.n > 0) {
    Eigen::Matrix<double, M, kErr> H = Eigen::Matrix<double, M, kErr>::Zero();
    H.template middleCols<M>(first).setIdentity();
    return kalman_update<M>(s, r, H, R, gate);
  }
  const Eigen::Matrix<double, kErr, M> PHt = s.P.template middleCols<M>(first);
  const Eigen::Matrix<double, M, M> S = PHt.template middleRows<M>(first) + R;
  return detail::correct<M>(s, r, PHt, S, gate);
}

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
  symmetrize(P);
  res.accepted = true;
  return res;
}

}  // namespace uwbfuse::fusion::ekf
