#pragma once
// Random test inputs for the estimator's unit tests: a state anywhere (any attitude, the biases
// of a poor MEMS part, a time offset, range offsets) and a random covariance.
#include "fusion/sim/random.h"
#include "fusion/state/imu_state.h"

namespace uwbfuse::fusion::testing {

inline Vec3 normal3(sim::Rng& r) { return Vec3(r.normal(), r.normal(), r.normal()); }

inline state::Nominal random_state(sim::Rng& r) {
  state::Nominal x;
  x.t = 10.0 * r.uniform();
  x.p = 5.0 * normal3(r);
  x.v = 1.0 * normal3(r);
  x.q = state::quat_exp(2.0 * normal3(r));
  x.ba = 0.2 * normal3(r);
  x.bg = 0.02 * normal3(r);
  x.td = 0.02 * r.normal();
  x.c = 0.1 * r.normal();
  for (int k = 0; k < kMaxAnchors; ++k) x.b(k) = 0.05 * r.normal();
  return x;
}

// Symmetric positive definite, entries of order `scale`.
template <int N>
Eigen::Matrix<double, N, N> random_spd(sim::Rng& r, double scale) {
  Eigen::Matrix<double, N, N> A;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) A(i, j) = r.normal();
  Eigen::Matrix<double, N, N> P = scale * (A * A.transpose() / N + 0.1 * Eigen::Matrix<double, N, N>::Identity());
  state::symmetrize(P);
  return P;
}

}  // namespace uwbfuse::fusion::testing
