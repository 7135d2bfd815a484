// IntegrityMonitor on constructed residual sequences, against its contract
// (integrity_monitor.h): consistent N(0,1) residuals raise nothing; long (NLOS) gated ranges,
// even many in a row, say nothing; short gated ranges are the evidence: a filter that jumped
// (its ranges come out short beyond the gate) is `lost` within ceil(lost_fraction * window)
// ranges; a covariance too small by k in sigma (median short |nu| = 0.674 k) is `inconsistent`
// once 0.674 k > inconsistent_median (k > 2.52), and not below it.
#include <catch2/catch.hpp>

#include <cmath>

#include "fusion/engine/integrity_monitor.h"
#include "fusion/sim/random.h"

using namespace uwbfuse::fusion;
using engine::IntegrityConfig;
using engine::IntegrityMonitor;

namespace {
// The owner's gate: |nu| beyond 3.29 (chi-square 1 dof, 99.9 %).
constexpr double kGate = 3.29;
bool gated(double nu) { return std::abs(nu) > kGate; }
}  // namespace

TEST_CASE("consistent residuals raise no alarm", "[integrity]") {
  IntegrityMonitor m;
  sim::Rng rng(11);
  int lost = 0, inconsistent = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double nu = rng.normal();
    m.add(nu, gated(nu));
    lost += m.lost();
    inconsistent += m.inconsistent();
  }
  // lost needs >= 6 of 24 short beyond 3.29 sigma (p = 5e-4 each): never in practice.
  CHECK(lost == 0);
  // inconsistent needs the median of ~12 half-normal |nu| above 1.7 (each p = 0.089): about
  // 3e-4 of the windows by the binomial tail; 0.5 % allows for the windows' overlap.
  CHECK(inconsistent < n / 200);
}

TEST_CASE("long NLOS ranges say nothing against the filter", "[integrity]") {
  IntegrityMonitor m;
  sim::Rng rng(12);
  for (int i = 0; i < 40; ++i) m.add(rng.normal(), false);
  // A rack between the tag and half the anchors: every other range +8 sigma, gated, for a long
  // time (more than lost_run in a row of gated ranges on those anchors).
  for (int i = 0; i < 200; ++i) {
    const double nu = (i % 2 == 0) ? 8.0 + rng.normal() : rng.normal();
    m.add(nu, gated(nu) || i % 2 == 0);
    CHECK_FALSE(m.lost());
  }
  // Every range long and gated: the run rule needs a third of them short.
  for (int i = 0; i < 50; ++i) {
    m.add(6.0, true);
    CHECK_FALSE(m.lost());
  }
}

TEST_CASE("a filter that jumped is lost within the documented number of ranges", "[integrity]") {
  const IntegrityConfig cfg;  // window 24, lost_fraction 0.25
  const int within = static_cast<int>(std::ceil(cfg.lost_fraction * cfg.window));  // 6
  IntegrityMonitor m(cfg);
  sim::Rng rng(13);
  for (int i = 0; i < 100; ++i) {
    const double nu = rng.normal();
    m.add(nu, gated(nu));
  }
  REQUIRE_FALSE(m.lost());
  // From now on the estimate is 50 cm off towards the anchors: its ranges come out ~ -10 sigma
  // on every other anchor (the rest still agree).
  int after = -1;
  for (int i = 0; i < 3 * within && after < 0; ++i) {
    const double nu = (i % 2 == 0) ? -10.0 + rng.normal() : rng.normal();
    m.add(nu, gated(nu));
    if (m.lost()) after = i / 2 + 1;  // short ranges so far
  }
  INFO("lost after " << after << " short ranges");
  CHECK(after > 0);
  CHECK(after <= within);
  // A clear() (the owner re-initialised) starts over.
  m.clear();
  CHECK_FALSE(m.lost());
  CHECK_FALSE(m.full());
}

TEST_CASE("the run rule: lost_run gated ranges with a third of them short", "[integrity]") {
  IntegrityConfig cfg;
  cfg.window = 64;  // never full here: only the run rule can fire
  {
    IntegrityMonitor m(cfg);
    for (int i = 0; i < cfg.lost_run; ++i) m.add(i % 3 == 0 ? -6.0 : 6.0, true);  // 6 of 16 short
    CHECK(m.lost());
  }
  {
    IntegrityMonitor m(cfg);
    int shorts = 0;
    for (int i = 0; i < cfg.lost_run; ++i) {
      const bool s = shorts < 5 && i % 3 == 0;  // 5 of 16 short: 15 < 16
      shorts += s;
      m.add(s ? -6.0 : 6.0, true);
    }
    CHECK_FALSE(m.lost());
    // One accepted range breaks the run.
    m.add(0.1, false);
    for (int i = 0; i < cfg.lost_run - 1; ++i) m.add(-6.0, true);
    CHECK_FALSE(m.lost());
    m.add(-6.0, true);
    CHECK(m.lost());
  }
}

TEST_CASE("a covariance too small by more than 2.5x in sigma is inconsistent", "[integrity]") {
  const IntegrityConfig cfg;
  // Threshold in k: 0.674 k = inconsistent_median.
  const double k_threshold = cfg.inconsistent_median / 0.674;
  REQUIRE(k_threshold == Approx(2.52).margin(0.01));
  auto fraction = [&](double k, std::uint64_t seed) {
    IntegrityMonitor m(cfg);
    sim::Rng rng(seed);
    int flagged = 0, counted = 0;
    for (int i = 0; i < 5000; ++i) {
      const double nu = k * rng.normal();
      m.add(nu, std::abs(nu) > 5.0);  // a wide gate, so `lost` stays out of the way
      if (m.full()) {
        ++counted;
        flagged += m.inconsistent();
      }
    }
    return static_cast<double>(flagged) / counted;
  };
  // k = 4: median short |nu| ~ 2.7 > 1.7 in almost every window of ~12 short ranges.
  CHECK(fraction(4.0, 21) > 0.8);
  // k = 1.2: each |nu| > 1.7 with p = 0.16; the median of ~12 rarely (~1 %).
  CHECK(fraction(1.2, 22) < 0.05);
}

TEST_CASE("too few short ranges decide nothing", "[integrity]") {
  IntegrityMonitor m;
  // A full window of long ranges and 7 (< min_short) very short but accepted ones.
  for (int i = 0; i < 17; ++i) m.add(1.0, false);
  for (int i = 0; i < 7; ++i) m.add(-3.0, false);
  REQUIRE(m.full());
  CHECK(m.short_median() == 0.0);
  CHECK_FALSE(m.inconsistent());
  m.add(-3.0, false);  // now 8 short (one long fell out)
  CHECK(m.short_median() == Approx(3.0));
  CHECK(m.inconsistent());
}
