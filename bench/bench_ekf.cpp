// The error-state EKF's two hot operations on one filter: an IMU predict (mechanisation plus
// P = F P F^T + Q) and one tightly coupled range update (gated, Joseph form, attitude reset).
// Before timing, the block-structured predict is checked against the dense F P F^T + Q it
// replaces, so a fast wrong answer cannot pass as a result.
#include <cmath>
#include <stdexcept>
#include <string>

#include "bench/bench_registry.h"
#include "fusion/ekf/gravity_alignment.h"
#include "fusion/ekf/imu_ekf.h"
#include "fusion/ekf/propagator.h"
#include "fusion/sim/random.h"

namespace {

using namespace uwbfuse::fusion;
using namespace uwbfuse::fusion::ekf;

constexpr double kG = 9.80665;

ImuEkf make_filter(ImuEkfConfig& cfg) {
  ImuEkf f;
  Mat3 pc = Mat3::Identity() * 0.01;
  f.initialise(0.0, Vec3(0.6, 0.6, 0.3), pc, attitude_from_gravity(Vec3(0.1, -0.05, kG), 0.4),
               Vec3(0.001, -0.002, 0.0005), cfg);
  return f;
}

// The structured predict must equal the dense formula (up to rounding).
void check_predict_against_dense() {
  sim::Rng rng(5);
  State s;
  ErrMat A;
  for (int i = 0; i < kErr; ++i)
    for (int j = 0; j < kErr; ++j) A(i, j) = 0.01 * rng.normal();
  s.P = A * A.transpose() + ErrMat::Identity() * 1e-4;
  s.x.q = quat_exp(Vec3(0.1, -0.2, 0.9));
  s.x.v = Vec3(0.2, -0.1, 0.0);
  s.x.ba = Vec3(0.01, 0.02, -0.01);
  s.x.bg = Vec3(0.001, 0.0, -0.002);
  const Vec3 acc(0.3, -0.2, 9.7), gyro(0.05, -0.1, 0.4);
  const double dt = 0.01;
  const ImuNoiseDensities n = paper_imu_noise();
  const ErrMat F = transition_matrix(s.x, acc, gyro, dt);
  const ErrMat dense = F * s.P * F.transpose() + process_noise(s.x, dt, n);
  propagate(s, acc, gyro, dt, kG, n);
  const double rel = (s.P - dense).norm() / dense.norm();
  if (!(rel < 1e-13)) throw std::runtime_error("structured predict differs from F P F^T + Q by " + std::to_string(rel));
}

uwbfuse::bench::Result predict() {
  check_predict_against_dense();
  ImuEkfConfig cfg;
  constexpr int kSteps = 50000;
  const double seconds = uwbfuse::bench::best_of(15, [&] {
    ImuEkf f = make_filter(cfg);
    ImuSample s{0.0, Vec3(0.1, -0.05, kG), Vec3(0.01, -0.02, 0.03)};
    f.add_imu(s);
    for (int i = 1; i <= kSteps; ++i) {
      s.t = i * 0.01;   // 100 Hz: one propagation step per sample
      s.acc.x() = 0.1 + 1e-3 * (i & 7);
      f.add_imu(s);
    }
    uwbfuse::bench::keep(f.state().P(0, 0) + f.state().x.p.x());
  });
  return {"ekf_predict_per_s", kSteps / seconds, "predicts/s"};
}

uwbfuse::bench::Result range_update() {
  ImuEkfConfig cfg;
  const Vec3 anchors[3] = {Vec3(0, 0, 0.3), Vec3(1.2, 0, 0.3), Vec3(0, 1.2, 0.3)};
  constexpr int kUpdates = 50000;
  constexpr int kRefresh = 64;   // restore the prior now and then, so P does not collapse
  int accepted = 0;
  const double seconds = uwbfuse::bench::best_of(15, [&] {
    const ImuEkf prior = make_filter(cfg);
    ImuEkf f = prior;
    accepted = 0;
    for (int i = 0; i < kUpdates; ++i) {
      if (i % kRefresh == 0) f = prior;
      const Vec3& a = anchors[i % 3];
      // A range consistent with the state (2 cm off), so the gate accepts and the full update runs.
      const double d = (f.state().x.p - a).norm() + 0.02 * ((i & 1) ? 1.0 : -1.0);
      accepted += f.update_range(a, d, 0.10).accepted;
    }
    uwbfuse::bench::keep(f.state().P(0, 0));
  });
  if (accepted != kUpdates) throw std::runtime_error("range updates were gated out: " + std::to_string(accepted));
  return {"ekf_range_update_per_s", kUpdates / seconds, "updates/s"};
}

const bool registered_predict = uwbfuse::bench::add("ekf_predict_per_s", predict);
const bool registered_range = uwbfuse::bench::add("ekf_range_update_per_s", range_update);

}  // namespace
