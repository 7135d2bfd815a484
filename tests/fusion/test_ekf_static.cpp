// The engine on a static target with known truth: the fused solution converges and beats the
// UWB-only one, with and without an IMU; a jump of the target is recovered from; bad input is
// counted and dropped.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "fusion/engine/tag_engine.h"
#include "fusion/sim/random.h"

using namespace uwbfuse::fusion;

namespace {

const std::vector<Vec3> kAnchors = {{0.0, 0.0, 0.3}, {1.2, 0.0, 0.3}, {0.0, 1.2, 0.3}};

struct StaticResult {
  double uwb_rms = 0, fused_rms = 0;  // m, over the scored window
  int n_uwb = 0, n_fused = 0;
  Fix last_fused;
  EngineCounters counters;
};

// Still tag at `truth` for `seconds`; IMU level and still at 100 Hz (when with_imu), 10 Hz
// ranges with Gaussian noise `sigma`. Errors are scored after `skip` seconds.
StaticResult run_static(const Vec3& truth, bool with_imu, double sigma, double seconds,
                        double skip, TagConfig cfg = {}, Vec3 jump = Vec3::Zero(),
                        double jump_t = 1e9) {
  cfg.ekf.range_sigma = sigma;  // the tight update's R is the sensor's white noise, as it is told
  TagEngine engine(kAnchors, cfg);
  sim::Rng rng(99);
  StaticResult r;
  double se_u = 0, se_f = 0;
  const Vec3 bg(0.002, -0.001, 0.003);  // rad/s gyro bias, to be estimated
  for (int k = 0; k < static_cast<int>(seconds * 100); ++k) {
    const double t = k * 0.01;
    if (with_imu) {
      ImuSample s;
      s.t = t;
      s.acc = Vec3(0.01 * rng.normal(), 0.01 * rng.normal(), 9.80665 + 0.01 * rng.normal());
      s.gyro = bg + Vec3(rng.normal(), rng.normal(), rng.normal()) * 0.003;
      engine.add_imu(s);
    }
    if (k % 10 != 5) continue;
    const Vec3 p = t >= jump_t ? Vec3(truth + jump) : truth;
    RangeEpoch e;
    e.t = t;
    for (int a = 0; a < 3; ++a) e.ranges[e.n++] = Range{a, (p - kAnchors[a]).norm() + sigma * rng.normal()};
    const FixBatch b = engine.add_ranges(e);
    for (int i = 0; i < b.n; ++i) {
      const Fix& f = b.fixes[i];
      if (f.source == FixSource::Fused) r.last_fused = f;
      if (t < skip) continue;
      const double e2 = (f.p - p).head<2>().squaredNorm();
      if (f.source == FixSource::Uwb) {
        se_u += e2;
        ++r.n_uwb;
      } else {
        se_f += e2;
        ++r.n_fused;
      }
    }
  }
  r.uwb_rms = std::sqrt(se_u / std::max(1, r.n_uwb));
  r.fused_rms = std::sqrt(se_f / std::max(1, r.n_fused));
  r.counters = engine.counters();
  return r;
}

}  // namespace

TEST_CASE("static target with IMU: fused converges and beats UWB-only", "[engine]") {
  const Vec3 truth(0.5, 0.4, 0.3);
  const StaticResult r = run_static(truth, true, 0.10, 20.0, 5.0);
  INFO("uwb rms " << r.uwb_rms << " m, fused rms " << r.fused_rms << " m");
  REQUIRE(r.n_fused > 100);
  CHECK(r.fused_rms < 0.3 * r.uwb_rms);
  CHECK(r.fused_rms < 0.03);
  CHECK(std::abs(r.last_fused.p.z() - 0.3) < 0.01);      // height constraint holds z
  CHECK(r.last_fused.v.norm() < 0.02);                   // ZUPT holds v
  CHECK(r.last_fused.cov.trace() < 0.03 * 0.03);         // and the filter knows it is good
  CHECK(r.counters.zupts > 100);
}

TEST_CASE("static target without IMU: constant-velocity fallback still beats UWB-only",
          "[engine]") {
  for (bool use_imu_flag : {true, false}) {
    TagConfig cfg;
    cfg.use_imu = use_imu_flag;  // true but no samples arrive: must fall back as well
    // The range-only default is tuned for a moving tag (range_accel_psd 0.5 m^2/s^3, the
    // Hanyang vehicle); a tag known to stand still is better served by the still-target density.
    const StaticResult moving = run_static(Vec3(0.7, 0.3, 0.3), false, 0.10, 20.0, 5.0, cfg);
    cfg.cv.range_accel_psd = cfg.cv.accel_psd;
    const StaticResult still = run_static(Vec3(0.7, 0.3, 0.3), false, 0.10, 20.0, 5.0, cfg);
    INFO("use_imu " << use_imu_flag << ": uwb rms " << moving.uwb_rms << " m, fused rms " << moving.fused_rms
                    << " m (moving-tag tuning), " << still.fused_rms << " m (still-tag tuning)");
    REQUIRE(moving.n_fused > 100);
    REQUIRE(still.n_fused > 100);
    CHECK(moving.fused_rms < 0.7 * moving.uwb_rms);
    CHECK(still.fused_rms < 0.5 * still.uwb_rms);
  }
}

TEST_CASE("a jump of the target is recovered from (gate, then reset to UWB)", "[engine]") {
  for (bool tight : {false, true}) {
    TagConfig cfg;
    cfg.tight_coupling = tight;
    // The tag is carried 0.4 m within one epoch at t = 10 s: the IMU saw nothing, the filter is
    // confident, every UWB update is gated out -- until the recovery policy resets position.
    const StaticResult r = run_static(Vec3(0.3, 0.3, 0.3), true, 0.05, 20.0, 14.0, cfg,
                                      Vec3(0.4, 0.3, 0.0), 10.0);
    INFO("tight " << tight << ": fused rms after recovery " << r.fused_rms << " m, resets "
                  << r.counters.ekf_resets);
    CHECK(r.counters.ekf_resets >= 1);
    CHECK(r.fused_rms < 0.05);
    CHECK(r.last_fused.cov.trace() < 0.05 * 0.05);
  }
}

TEST_CASE("bad input is counted and dropped, never fatal", "[engine]") {
  TagEngine engine(kAnchors, TagConfig{});
  RangeEpoch e;
  e.t = 1.0;
  e.n = 3;
  e.ranges[0] = {0, 0.5};
  e.ranges[1] = {1, std::nan("")};
  e.ranges[2] = {2, 0.5};
  CHECK(engine.add_ranges(e).n == 0);
  e.ranges[1] = {5, 0.5};  // no anchor 5
  CHECK(engine.add_ranges(e).n == 0);
  e.n = 99;  // corrupt count
  CHECK(engine.add_ranges(e).n == 0);
  ImuSample s;
  s.t = 1.0;
  s.acc = Vec3(0, std::nan(""), 9.8);
  CHECK(engine.add_imu(s).n == 0);
  CHECK(engine.counters().bad_epochs == 3);
  CHECK(engine.counters().bad_imu == 1);
  // Two ranges: too few to solve, so they wait for the rest of their ranging cycle (a tag may
  // report its anchors one at a time). When the same anchors come again the cycle closes with
  // two ranges: no UWB fix, counted as a failure, nothing else lost.
  RangeEpoch two;
  two.t = 1.1;
  two.n = 2;
  two.ranges[0] = {0, 0.5};
  two.ranges[1] = {1, 0.9};
  CHECK(engine.add_ranges(two).n == 0);
  CHECK(engine.counters().uwb_failures == 0);
  two.t = 1.2;
  CHECK(engine.add_ranges(two).n == 0);
  CHECK(engine.counters().uwb_failures == 1);
}
