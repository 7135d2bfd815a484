// The UWB/IMU filter's (filter/imu_filter.h) two hot operations: an IMU predict (mechanisation
// plus the block-structured P = F P F^T + Q, state/propagator.h) and one raw range update
// (robust weight, gate, iterated EKF, Joseph form, attitude reset: update/range_update.h).
// The structured covariance step is checked against the dense F P F^T + Q by a unit test, not
// here.
//
// ekf_predict_per_s keeps its meaning from the old estimator: one IMU sample propagated with its
// covariance step. The filter normally takes one covariance step per `covariance_interval` of
// samples (0.02 s: every second sample at 100 Hz), so that benchmark sets the interval to 0;
// imu_filter_samples_per_s is the same loop with the default interval, what the engine runs.
#include <stdexcept>
#include <string>

#include "bench/bench_registry.h"
#include "fusion/engine/tag_config.h"
#include "fusion/filter/imu_filter.h"
#include "fusion/filter/range_track.h"
#include "fusion/state/gravity_alignment.h"

namespace {

using namespace uwbfuse::fusion;
using filter::ImuFilter;
using filter::ImuFilterConfig;
using filter::RangeTrack;

constexpr double kG = 9.80665;
constexpr int kSlots = 3;  // one bias slot per anchor, as the engine gives a tag with 3 anchors

ImuFilter make_filter(const ImuFilterConfig& cfg) {
  const TagConfig tc;
  RangeTrack::VecN x = RangeTrack::VecN::Zero();
  x.segment<3>(RangeTrack::kP) = Vec3(0.6, 0.6, 0.3);
  RangeTrack::MatN P = RangeTrack::MatN::Zero();
  P.block<3, 3>(RangeTrack::kP, RangeTrack::kP).diagonal().setConstant(0.01);
  P.block<3, 3>(RangeTrack::kV, RangeTrack::kV).diagonal().setConstant(0.01);
  P(RangeTrack::kC, RangeTrack::kC) = tc.init_sigma_range_offset * tc.init_sigma_range_offset;
  for (int k = 0; k < kSlots; ++k)
    P(RangeTrack::kB + k, RangeTrack::kB + k) = tc.init_sigma_anchor_bias * tc.init_sigma_anchor_bias;
  RangeTrack track;
  track.initialise(0.0, x, P, tc.track);
  filter::AttitudePrior att;
  att.q = state::attitude_from_gravity(Vec3(0.1, -0.05, kG), 0.4);
  att.gyro_bias = Vec3(0.001, -0.002, 0.0005);
  ImuFilter f;
  f.initialise(0.0, track, kSlots, att, cfg);
  return f;
}

// kSteps IMU samples at 100 Hz through add_imu; seconds of the fastest of 15 runs.
double time_predicts(const ImuFilterConfig& cfg, int steps) {
  return uwbfuse::bench::best_of(15, [&] {
    ImuFilter f = make_filter(cfg);
    ImuSample s{0.0, Vec3(0.1, -0.05, kG), Vec3(0.01, -0.02, 0.03)};
    f.add_imu(s);
    for (int i = 1; i <= steps; ++i) {
      s.t = i * 0.01;  // 100 Hz: one propagation step per sample
      s.acc.x() = 0.1 + 1e-3 * (i & 7);
      f.add_imu(s);
    }
    const state::ImuState& st = f.state();
    uwbfuse::bench::keep(st.P(0, 0) + st.x.p.x());
  });
}

uwbfuse::bench::Result predict() {
  ImuFilterConfig cfg = TagConfig{}.imu;
  cfg.covariance_interval = 0.0;  // a covariance step with every sample
  constexpr int kSteps = 50000;
  return {"ekf_predict_per_s", kSteps / time_predicts(cfg, kSteps), "predicts/s"};
}

uwbfuse::bench::Result samples() {
  const ImuFilterConfig cfg = TagConfig{}.imu;  // the engine's covariance interval
  constexpr int kSteps = 50000;
  return {"imu_filter_samples_per_s", kSteps / time_predicts(cfg, kSteps), "samples/s"};
}

uwbfuse::bench::Result range_update() {
  const TagConfig tc;
  const ImuFilterConfig cfg = tc.imu;
  const Vec3 anchors[3] = {Vec3(0, 0, 0.3), Vec3(1.2, 0, 0.3), Vec3(0, 1.2, 0.3)};
  constexpr int kUpdates = 50000;
  constexpr int kRefresh = 64;  // restore the prior now and then, so P does not collapse
  int accepted = 0;
  const double seconds = uwbfuse::bench::best_of(15, [&] {
    const ImuFilter prior = make_filter(cfg);
    ImuFilter f = prior;
    accepted = 0;
    for (int i = 0; i < kUpdates; ++i) {
      if (i % kRefresh == 0) f = prior;
      update::RangeObservation o;
      o.anchor = anchors[i % 3];
      o.slot = i % 3;
      o.t = f.state_unsettled().x.t;
      o.sigma = 0.10;
      // A range consistent with the state (2 cm off), so the gate accepts and the full update runs.
      o.d = (f.antenna_position() - o.anchor).norm() + 0.02 * ((i & 1) ? 1.0 : -1.0);
      accepted += f.update_range(o, tc.robust, tc.iterated).accepted;
    }
    uwbfuse::bench::keep(f.state().P(0, 0));
  });
  if (accepted != kUpdates) throw std::runtime_error("range updates were gated out: " + std::to_string(accepted));
  return {"ekf_range_update_per_s", kUpdates / seconds, "updates/s"};
}

const bool registered_predict = uwbfuse::bench::add("ekf_predict_per_s", predict);
const bool registered_samples = uwbfuse::bench::add("imu_filter_samples_per_s", samples);
const bool registered_range = uwbfuse::bench::add("ekf_range_update_per_s", range_update);

}  // namespace
