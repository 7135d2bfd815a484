// RangeNoiseScale against its contract (range_noise_scale.h): fed the normalised residuals
// nu = e / (k_now sigma) of ranges whose true noise is k_true sigma, the scale converges to
// k_true (the square root of the ratio of the residual variance to the predicted variance),
// floored at 1 and capped at kMax; long (NLOS) ranges and gated ranges do not count.
#include <catch2/catch.hpp>

#include <cmath>

#include "fusion/engine/range_noise_scale.h"
#include "fusion/sim/random.h"

using namespace uwbfuse::fusion;
using engine::RangeNoiseScale;

namespace {

struct Result {
  double final_scale = 0.0;
  double mean_late = 0.0;  // the scale averaged over the second half of the ranges
};

// `n` ranges with noise k_true sigma; a fraction `nlos` of them lengthened by 3-10 sigma (NLOS),
// the gate (|nu| > 3.29 under the current scale) applied as the owner does.
Result run(double k_true, int n, double nlos, std::uint64_t seed) {
  const double sigma = 0.05;
  RangeNoiseScale s;
  sim::Rng rng(seed);
  double sum = 0.0;
  int m = 0;
  for (int i = 0; i < n; ++i) {
    double e = k_true * sigma * rng.normal();
    if (rng.uniform() < nlos) e += sigma * (3.0 + 7.0 * rng.uniform());
    const double nu = e / (sigma * s.scale());
    s.add(nu, std::abs(nu) > 3.29);
    if (i >= n / 2) {
      sum += s.scale();
      ++m;
    }
  }
  return {s.scale(), sum / m};
}

}  // namespace

TEST_CASE("the scale converges to the true noise ratio", "[range_noise_scale]") {
  for (const double k : {1.5, 2.0, 3.0}) {
    // 40000 ranges: ~20000 short, ~400 windows; each step moves halfway (in log) with a
    // median of 48 half-normals (~17 % spread -> ~10 % per step): the late average is good to a
    // few per cent. The gate at 3.29 under the learnt scale drops ~0.1 % of the short side.
    const Result r = run(k, 40000, 0.0, 100 + static_cast<std::uint64_t>(10 * k));
    INFO("k " << k << " final " << r.final_scale << " late mean " << r.mean_late);
    CHECK(r.mean_late == Approx(k).epsilon(0.06));
    CHECK(r.final_scale == Approx(k).epsilon(0.3));
  }
}

TEST_CASE("NLOS (long) ranges do not inflate the scale", "[range_noise_scale]") {
  // 30 % of the ranges lengthened by 3-10 sigma: only the short side counts, so the scale still
  // comes out near the white noise's ratio (2), not the mixture's spread.
  const Result r = run(2.0, 40000, 0.3, 7);
  INFO("late mean " << r.mean_late);
  CHECK(r.mean_late == Approx(2.0).epsilon(0.08));
  // Line-of-sight noise as configured with the same NLOS: the scale stays near 1.
  const Result one = run(1.0, 40000, 0.3, 8);
  CHECK(one.mean_late < 1.1);
}

TEST_CASE("the configuration is a floor and kMax a cap", "[range_noise_scale]") {
  // Ranges better than configured: the scale never goes below 1.
  const Result low = run(0.5, 20000, 0.0, 3);
  CHECK(low.final_scale == 1.0);
  CHECK(low.mean_late == 1.0);
  // Far worse than kMax: capped.
  const Result high = run(10.0, 20000, 0.0, 4);
  CHECK(high.final_scale == RangeNoiseScale::kMax);
}

TEST_CASE("nothing moves before a full window of short ranges, gated ones not counted", "[range_noise_scale]") {
  RangeNoiseScale s;
  // Long ranges and gated short ranges never count.
  for (int i = 0; i < 1000; ++i) s.add(5.0, false);
  for (int i = 0; i < 1000; ++i) s.add(-5.0, true);
  CHECK(s.scale() == 1.0);
  // 47 short ranges at |nu| = 2 x 0.674: not yet a window.
  for (int i = 0; i < RangeNoiseScale::kWindow - 1; ++i) s.add(-2.0 * RangeNoiseScale::kHalfNormalMedian, false);
  CHECK(s.scale() == 1.0);
  // The 48th closes it: median ratio 2, the scale moves halfway in log: sqrt(2).
  s.add(-2.0 * RangeNoiseScale::kHalfNormalMedian, false);
  CHECK(s.scale() == Approx(std::sqrt(2.0)).epsilon(1e-9));
}
