// Clock alignment against a simulated device clock with known drift, offset, wrap and jitter.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "drivers/time/clock_aligner.h"

using namespace uwbfuse::drivers;

namespace {

constexpr double kWrap = 4294967.296;   // 2^32 ms in seconds

struct Run {
  double max_error_after_warmup = 0.0;
  double mean_error_after_warmup = 0.0;
  double final_drift = 0.0;
};

// The device stamps each message with its own clock, truncated to whole ms as the firmware does:
// device = floor((t * (1 + drift) + start) in ms) mod 2^32 ms; the message arrives at t + 100 s +
// latency, latency ~ U(0, jitter). The exact answer for a stamp is the run-clock instant at which
// the device clock read that value: 100 + (unwrapped stamp - start) / (1 + drift).
Run simulate(ClockAligner& a, double drift, double jitter, double start_device, double rate_hz, double seconds,
             double warmup, unsigned seed, double stall_at = -1.0, double stall_s = 0.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> lat(0.0, jitter);
  Run r;
  double sum = 0;
  int n = 0;
  const auto steps = static_cast<long>(seconds * rate_hz);
  for (long i = 0; i < steps; ++i) {
    const double t = static_cast<double>(i) / rate_hz;
    const double unwrapped = std::floor((t * (1.0 + drift) + start_device) * 1000.0) / 1000.0;
    const double device = std::fmod(unwrapped, kWrap);
    double arrival = t + 100.0 + lat(rng);
    if (stall_at >= 0 && t >= stall_at && t < stall_at + stall_s) arrival += (stall_at + stall_s - t);
    const double aligned = a.align(device, arrival);
    const double expected = 100.0 + (unwrapped - start_device) / (1.0 + drift);
    if (t >= warmup) {
      const double err = std::fabs(aligned - expected);
      r.max_error_after_warmup = std::max(r.max_error_after_warmup, err);
      sum += err;
      ++n;
    }
  }
  r.mean_error_after_warmup = n ? sum / n : 0.0;
  r.final_drift = a.drift();
  return r;
}

}  // namespace

TEST_CASE("clock aligner: 100 ppm drift, 0-10 ms jitter, through a uint32 ms wrap", "[clock]") {
  ClockAligner a;
  // Starts 120 s before the 2^32 ms wrap; 600 s at 100 Hz; judged after 15 s of warm-up (the
  // drift is fitted from 12 one-second blocks on).
  const Run r = simulate(a, 100e-6, 0.010, kWrap - 120.0, 100.0, 600.0, 15.0, 7);
  INFO("max error " << r.max_error_after_warmup * 1e3 << " ms, mean " << r.mean_error_after_warmup * 1e3
                    << " ms, drift " << r.final_drift * 1e6 << " ppm");
  CHECK(r.max_error_after_warmup < 0.001);
  CHECK(a.wraps() == 1);
  CHECK(a.clock_jumps() == 0);
  // offset = arrival - device decreases by 100 us per device second: rate ~ -100 ppm.
  CHECK(r.final_drift * 1e6 == Approx(-100.0).margin(5.0));
}

TEST_CASE("clock aligner: 10 Hz UWB reports with 100 ppm drift stay within 1 ms", "[clock]") {
  // At 10 Hz a block needs 2 s to hold 20 messages, so the drift fit starts after 24 s.
  ClockAligner a;
  const Run r = simulate(a, -100e-6, 0.010, 10511.403, 10.0, 600.0, 45.0, 3);
  INFO("max error " << r.max_error_after_warmup * 1e3 << " ms, mean " << r.mean_error_after_warmup * 1e3 << " ms");
  CHECK(r.max_error_after_warmup < 0.001);
}

TEST_CASE("clock aligner: without drift estimation a 100 ppm clock drifts out of the window", "[clock]") {
  // The same run with a constant-offset model: the window minimum lags the drifting offset, which
  // is why the line fit exists. This guards the test above against passing trivially.
  ClockAlignerConfig cfg;
  cfg.estimate_drift = false;
  ClockAligner a(cfg);
  // A slow device clock makes (arrival - device) grow, so the window minimum lags it.
  const Run r = simulate(a, -100e-6, 0.010, 0.0, 100.0, 600.0, 15.0, 7);
  CHECK(r.max_error_after_warmup > 0.002);
}

TEST_CASE("clock aligner: a 3 s USB stall does not pull the estimate", "[clock]") {
  ClockAligner a;
  const Run r = simulate(a, 100e-6, 0.010, 5000.0, 100.0, 300.0, 15.0, 11, 100.0, 3.0);
  INFO("max error " << r.max_error_after_warmup * 1e3 << " ms");
  // During the stall the messages themselves are late, but their device stamps are not: the
  // aligned times stay on the run clock.
  CHECK(r.max_error_after_warmup < 0.001);
  CHECK(a.relearns() == 0);   // the draining queue's latency falls: not a level change
}

namespace {

// A 100 Hz stream with 100 ppm drift and U(0, 10 ms) latency, as in simulate(), plus level changes
// the aligner cannot tell from latency by one message: the device clock stepping back by
// step_back_s at each of step_at (it then reads that much less from there on), the latency rising
// by latency_rise_s from rise_at and staying, and single messages (every spike_every-th) 200 ms
// late. The truth for a message is the run-clock instant it was stamped (the stamp's truncation
// included), so a step back does not move it.
struct LevelChanges {
  std::vector<double> step_at;
  double step_back_s = 0.0;
  double rise_at = -1.0, latency_rise_s = 0.0;
  int spike_every = 0;
};

struct LevelRun {
  double max_error_settled = 0.0;   // over messages at least `settle` s after every change
  double max_error_unsettled = 0.0;  // over the others (after warm-up)
  std::vector<double> relearn_delay; // s from each change to the re-learn that followed it
  double drift_after_relearn = 0.0;  // drift() 1 s after the first re-learn, s/s
};

LevelRun simulate_levels(ClockAligner& a, const LevelChanges& c, double seconds, double settle, unsigned seed) {
  constexpr double drift = 100e-6, start = 3000.0, rate_hz = 100.0, warmup = 15.0;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> lat(0.0, 0.010);
  std::vector<double> changes = c.step_at;
  if (c.rise_at >= 0) changes.push_back(c.rise_at);
  std::sort(changes.begin(), changes.end());
  LevelRun r;
  std::uint64_t relearns = a.relearns();
  double relearned_at = -1.0;
  const auto steps = static_cast<long>(seconds * rate_hz);
  for (long i = 0; i < steps; ++i) {
    const double t = static_cast<double>(i) / rate_hz;
    double back = 0.0;
    for (double s : c.step_at) back += t >= s ? c.step_back_s : 0.0;
    const double clock = t * (1.0 + drift) + start - back;
    const double device = std::floor(clock * 1000.0) / 1000.0;
    double arrival = t + 100.0 + lat(rng);
    if (c.rise_at >= 0 && t >= c.rise_at) arrival += c.latency_rise_s;
    if (c.spike_every > 0 && i % c.spike_every == 0) arrival += 0.200;
    const double aligned = a.align(device, arrival);
    const double expected = 100.0 + (device + back - start) / (1.0 + drift);
    double since = 1e9;   // s since the latest change
    for (double ch : changes)
      if (t >= ch) since = t - ch;
    if (a.relearns() != relearns) {
      relearns = a.relearns();
      r.relearn_delay.push_back(since);
      relearned_at = t;
    }
    if (relearned_at >= 0 && t <= relearned_at + 1.0) r.drift_after_relearn = a.drift();
    if (t < warmup) continue;
    const double err = std::fabs(aligned - expected);
    double& worst = since >= settle ? r.max_error_settled : r.max_error_unsettled;
    worst = std::max(worst, err);
  }
  return r;
}

}  // namespace

TEST_CASE("clock aligner: a device clock step back of 0.6 s is re-learned within 2 s", "[clock]") {
  ClockAligner a;
  LevelChanges c;
  c.step_at = {60.0};
  c.step_back_s = 0.6;
  const LevelRun r = simulate_levels(a, c, 120.0, 2.0, 13);
  INFO("settled max error " << r.max_error_settled * 1e3 << " ms, before re-learning "
                            << r.max_error_unsettled * 1e3 << " ms");
  REQUIRE(r.relearn_delay.size() == 1);
  CHECK(r.relearn_delay[0] <= 2.0);
  CHECK(a.relearns() == 1);
  CHECK(a.clock_jumps() == 0);   // under reset_threshold_s: not a restart
  CHECK(r.max_error_settled < 0.001);
  // Until then the messages are placed early by the step (the output goes back by 0.6 s at the
  // step, and forward again at the re-learn): that is what the re-learn bounds.
  CHECK(r.max_error_unsettled == Approx(0.6).margin(0.02));
  // The drift fit survives the re-anchoring (a restart would have no drift for 12 s, a fit across
  // the step one of thousands of ppm). The re-anchored minima carry the bias of the run's minimum
  // (about 0.1 ms at 100 Hz), which tilts the fit by up to ~20 ppm until they leave the window.
  INFO("drift after " << r.drift_after_relearn * 1e6 << " ppm");
  CHECK(r.drift_after_relearn * 1e6 == Approx(-100.0).margin(25.0));
}

TEST_CASE("clock aligner: steps back adding up to 2 s are each re-learned", "[clock]") {
  ClockAligner a;
  LevelChanges c;
  c.step_at = {40.0, 50.0, 60.0, 70.0};
  c.step_back_s = 0.5;
  const LevelRun r = simulate_levels(a, c, 120.0, 2.0, 17);
  INFO("settled max error " << r.max_error_settled * 1e3 << " ms");
  CHECK(a.relearns() == 4);
  for (double d : r.relearn_delay) CHECK(d <= 2.0);
  CHECK(a.clock_jumps() == 0);
  CHECK(r.max_error_settled < 0.001);
}

TEST_CASE("clock aligner: a device clock step forward of 0.5 s keeps the drift fit", "[clock]") {
  // The line follows a lower level at once (it is the new minimum), but the window's older minima
  // would tilt the drift fit by the step over the window once the step's block closes.
  ClockAligner a;
  LevelChanges c;
  c.step_at = {60.0};
  c.step_back_s = -0.5;
  const LevelRun r = simulate_levels(a, c, 120.0, 2.0, 29);
  INFO("settled max error " << r.max_error_settled * 1e3 << " ms, before " << r.max_error_unsettled * 1e3 << " ms");
  REQUIRE(r.relearn_delay.size() == 1);
  CHECK(r.relearn_delay[0] <= 2.0);
  CHECK(a.clock_jumps() == 0);
  CHECK(r.max_error_settled < 0.001);
  INFO("drift after " << r.drift_after_relearn * 1e6 << " ppm");
  CHECK(r.drift_after_relearn * 1e6 == Approx(-100.0).margin(25.0));   // as for the step back
}

TEST_CASE("clock aligner: a lasting 300 ms latency rise is re-learned within 2 s", "[clock]") {
  ClockAligner a;
  LevelChanges c;
  c.rise_at = 60.0;
  c.latency_rise_s = 0.300;
  const LevelRun r = simulate_levels(a, c, 120.0, 2.0, 19);
  INFO("settled max error " << r.max_error_settled * 1e3 << " ms");
  REQUIRE(r.relearn_delay.size() == 1);
  CHECK(r.relearn_delay[0] <= 2.0);
  // The new latency is indistinguishable from a clock step, so it becomes part of the offset: the
  // messages are placed 300 ms late from then on, in order (a known latency is min_latency_s).
  CHECK(r.max_error_settled == Approx(0.300).margin(0.001));
}

TEST_CASE("clock aligner: single 200 ms latency spikes do not re-learn", "[clock]") {
  ClockAligner a;
  LevelChanges c;
  c.spike_every = 37;   // about 3 a second, one message at a time
  const LevelRun r = simulate_levels(a, c, 120.0, 0.0, 23);
  INFO("max error " << r.max_error_settled * 1e3 << " ms");
  CHECK(a.relearns() == 0);
  CHECK(a.clock_jumps() == 0);
  CHECK(r.max_error_settled < 0.001);
}

TEST_CASE("clock aligner: a device restart is detected and re-learned", "[clock]") {
  ClockAligner a;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> lat(0.0, 0.010);
  double worst_after = 0;
  for (int i = 0; i < 6000; ++i) {
    const double t = i * 0.01;
    // Device power-cycles at t = 30 s: its clock restarts from 0.
    const double device = t < 30.0 ? 7000.0 + t : (t - 30.0);
    const double aligned = a.align(std::round(device * 1000) / 1000, t + lat(rng));
    if (t > 35.0) worst_after = std::max(worst_after, std::fabs(aligned - t));
  }
  CHECK(a.clock_jumps() == 1);
  CHECK(worst_after < 0.001);
}

TEST_CASE("clock aligner: known minimum latency is subtracted", "[clock]") {
  ClockAlignerConfig cfg;
  cfg.min_latency_s = 0.004;
  ClockAligner a(cfg);
  double last = 0;
  for (int i = 0; i < 1000; ++i) last = a.align(50.0 + i * 0.01, 10.0 + i * 0.01 + 0.004);
  CHECK(last == Approx(10.0 + 999 * 0.01).margin(1e-9));
}
