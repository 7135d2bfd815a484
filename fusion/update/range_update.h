#pragma once
// One raw range into a filter of any state dimension N: robust weight, gate, iterated EKF.
// The two filters (the UWB/IMU one and the range-only track) differ only in their range model,
// which the caller passes as `model(dx, h, H)`: the predicted range h (m) and its Jacobian row H
// at the state corrected by dx. The update iterates (Gauss-Newton on the same prior, Bell &
// Cathey's iterated EKF) while the correction moves the linearisation point: near an anchor, or
// near the plane of coplanar anchors where a range depends on the height only to second order, a
// single linearisation overshoots.
#include <Eigen/Core>
#include <cmath>

#include "fusion/core/kalman.h"
#include "fusion/update/robust_weight.h"

namespace uwbfuse::fusion::update {

struct RangeUpdateResult {
  bool accepted = false;   // used (perhaps down-weighted)
  bool gated = false;      // beyond the gate: not used
  double nu = 0.0;         // normalised residual before the update (sign: + the range is long)
  double residual = 0.0;   // m, the same before normalising
  double log_det_s = 0.0;  // log S (m^2) before the update, for likelihood comparisons
  double inflation = 1.0;  // the robust variance inflation applied (1: full weight)
};

struct RangeUpdateOptions {
  int max_iterations = 3;        // linearisations at most
  double iterate_above_m = 0.01; // re-linearise while the position correction moves by more (m)
};

// P is updated in place (Joseph form); dx receives the correction to apply to the nominal state
// (zero when not accepted). `sigma`: the range's standard deviation (m), diagnostics included.
// `first_position`: where the position sits in the state (to measure the correction's size).
// P H^T for a range's row H, which touches about half the states (the position, velocity,
// attitude, time offset, the common offset and one bias slot of the UWB/IMU filter).
template <int N>
Eigen::Matrix<double, N, 1> times_range_row(const Eigen::Matrix<double, N, N>& P, const Eigen::Matrix<double, 1, N>& H) {
  Eigen::Matrix<double, N, 1> r = Eigen::Matrix<double, N, 1>::Zero();
  for (int j = 0; j < N; ++j)
    if (H(j) != 0.0) r.noalias() += P.col(j) * H(j);
  return r;
}

template <int N, class Model>
RangeUpdateResult robust_range_update(Eigen::Matrix<double, N, N>& P, double z, double sigma, const RobustConfig& rc,
                                      const RangeUpdateOptions& opt, int first_position, Model&& model,
                                      Eigen::Matrix<double, N, 1>& dx) {
  using Row = Eigen::Matrix<double, 1, N>;
  using Col = Eigen::Matrix<double, N, 1>;
  RangeUpdateResult res;
  dx.setZero();
  double h = 0.0;
  Row H;
  model(dx, h, H);
  Col PHt = times_range_row<N>(P, H);
  double S = H.dot(PHt) + sigma * sigma;
  if (!(S > 0.0) || !std::isfinite(z - h)) return res;
  res.residual = z - h;
  res.nu = res.residual / std::sqrt(S);
  res.log_det_s = std::log(S);
  if (std::abs(res.nu) > rc.reject_nu) {
    res.gated = true;
    return res;
  }
  res.inflation = huber_variance_inflation(res.nu * res.nu, rc);
  const double R = sigma * sigma * res.inflation;
  Col K;
  for (int it = 0; it < opt.max_iterations; ++it) {
    S = H.dot(PHt) + R;
    K = PHt / S;
    // Residual of the linearisation at x0 (+) dx, projected back to the prior's error: z - h(x_i)
    // - H_i (0 - dx_i).
    const Col next = K * (z - h + H.dot(dx));
    const double moved = (next.template segment<3>(first_position) - dx.template segment<3>(first_position)).norm();
    dx = next;
    if (it + 1 == opt.max_iterations || moved < opt.iterate_above_m) break;
    model(dx, h, H);
    PHt = times_range_row<N>(P, H);
  }
  const Eigen::Matrix<double, 1, 1> S1(S);
  core::detail::add_joseph_correction<N, 1>(P, K, S1, PHt);
  res.accepted = true;
  return res;
}

}  // namespace uwbfuse::fusion::update
