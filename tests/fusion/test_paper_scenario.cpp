// The reference experiment in simulation (known truth): the scenario's contract, determinism,
// and the accuracy targets -- UWB-only calibrated to the paper, fused beating the paper's EKF.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>

#include "paper_run.h"

using namespace uwbfuse::fusion;

TEST_CASE("paper scenario: geometry, ordering, rates and device quantization", "[sim]") {
  sim::PaperScenario sc;
  REQUIRE(sc.anchors().size() == 3);
  CHECK(sc.anchors()[1] == Vec3(1.2, 0.0, 0.3));
  REQUIRE(sc.reference_points().size() == 9);
  CHECK(sc.reference_points()[0] == Vec3(0.9, 0.9, 0.3));
  CHECK(sc.reference_points()[8] == Vec3(0.3, 0.3, 0.3));
  CHECK(sc.duration() > 9 * 15.0);
  sim::SimEvent ev;
  double last_t = -1.0;
  int last_kind = -1;
  long n_imu = 0, n_uwb = 0, n_truth = 0;
  bool order_ok = true, quant_ok = true;
  const double acc_lsb = 9.80665 / 16384.0, gyro_lsb = M_PI / 180.0 / 32.8;
  auto on_grid = [](double v, double lsb) { return std::abs(v / lsb - std::round(v / lsb)) < 1e-6; };
  while (sc.next(ev)) {
    // Tie order by contract: Truth, then Imu, then Ranges.
    const int kind = ev.kind == sim::SimEvent::Kind::Truth ? 0 : ev.kind == sim::SimEvent::Kind::Imu ? 1 : 2;
    if (ev.t < last_t || (ev.t == last_t && kind < last_kind)) order_ok = false;
    last_t = ev.t;
    last_kind = kind;
    quant_ok = quant_ok && on_grid(ev.t, 1e-3);
    if (ev.kind == sim::SimEvent::Kind::Imu) {
      ++n_imu;
      for (int i = 0; i < 3; ++i)
        quant_ok = quant_ok && on_grid(ev.imu.acc[i], acc_lsb) && on_grid(ev.imu.gyro[i], gyro_lsb);
    } else if (ev.kind == sim::SimEvent::Kind::Ranges) {
      ++n_uwb;
      for (int i = 0; i < ev.ranges.n; ++i) quant_ok = quant_ok && on_grid(ev.ranges.ranges[i].d, 1e-3);
    } else {
      ++n_truth;
    }
  }
  CHECK(order_ok);
  CHECK(quant_ok);
  CHECK(std::abs(n_imu - sc.duration() * 100.0) < 2);
  CHECK(std::abs(n_uwb - sc.duration() * 10.0) < 2);
  CHECK(std::abs(n_truth - sc.duration() * 50.0) < 2);
}

TEST_CASE("paper scenario at rest reads gravity: a level still IMU reads about (0, 0, +9.81)",
          "[sim]") {
  sim::PaperScenario sc;
  sim::SimEvent ev;
  Vec3 sum = Vec3::Zero();
  int n = 0;
  while (sc.next(ev) && ev.t < 5.0)
    if (ev.kind == sim::SimEvent::Kind::Imu) {
      sum += ev.imu.acc;
      ++n;
    }
  const Vec3 mean = sum / n;
  CHECK(mean.z() == Approx(9.80665).margin(0.1));
  CHECK(mean.head<2>().norm() < 0.3);  // mounting tilt ~1 deg plus bias
}

TEST_CASE("same seed gives identical output bit for bit; another seed differs", "[sim][engine]") {
  sim::PaperScenarioConfig sc;
  sc.seed = 4;
  const auto a = testing::run_paper(sc, TagConfig{});
  const auto b = testing::run_paper(sc, TagConfig{});
  REQUIRE(a.fixes.size() == b.fixes.size());
  REQUIRE(a.truth.size() == b.truth.size());
  bool same = true;
  for (std::size_t i = 0; i < a.fixes.size(); ++i) {
    const Fix &x = a.fixes[i], &y = b.fixes[i];
    same = same && x.t == y.t && x.source == y.source &&
           std::memcmp(x.p.data(), y.p.data(), sizeof(double) * 3) == 0 &&
           std::memcmp(x.cov.data(), y.cov.data(), sizeof(double) * 9) == 0;
  }
  CHECK(same);
  sc.seed = 5;
  const auto c = testing::run_paper(sc, TagConfig{});
  bool differs = c.fixes.size() != a.fixes.size();
  for (std::size_t i = 0; !differs && i < a.fixes.size(); ++i) differs = a.fixes[i].p != c.fixes[i].p;
  CHECK(differs);
}

TEST_CASE("paper scenario accuracy over the stops, seeds 1..3", "[sim][engine][accuracy]") {
  // The paper: UWB-only mean 14.82 cm, max 26.40 cm; EKF fusion mean 10.33 cm, max 13.68 cm.
  for (std::uint64_t seed : {1, 2, 3}) {
    sim::PaperScenarioConfig sc;
    sc.seed = seed;
    const auto run = testing::run_paper(sc, TagConfig{});
    const auto uwb = stats::summarize(testing::stop_errors(run, FixSource::Uwb));
    const auto fused = stats::summarize(testing::stop_errors(run, FixSource::Fused));
    INFO("seed " << seed << ": uwb mean " << 100 * uwb.mean << " cm max " << 100 * uwb.max
                 << " cm; fused mean " << 100 * fused.mean << " cm max " << 100 * fused.max << " cm");
    REQUIRE(uwb.n > 1000);
    REQUIRE(fused.n > 1000);
    // UWB-only calibrated to the paper's mean and max (docs/simulator.md, "Calibration").
    CHECK(uwb.mean > 0.135);
    CHECK(uwb.mean < 0.16);
    CHECK(uwb.max > 0.22);
    CHECK(uwb.max < 0.32);
    // Fused, with the range offset estimated: the target, far below the paper's EKF.
    CHECK(fused.mean <= 0.05);
    CHECK(fused.max <= 0.10);
    CHECK(run.counters.bad_epochs == 0);
    CHECK(run.counters.bad_imu == 0);
    // The offset the filter found is the simulator's (the per-anchor residuals, sigma 7 mm, are
    // not observable and pull the estimate by their projection on the redundant direction).
    REQUIRE(run.range_offset.estimated);
    CHECK(std::abs(run.range_offset.c - run.true_range_offset) < 0.015);
  }
}

TEST_CASE("paper scenario without IMU: range-only fallback still emits fused fixes, no worse than UWB",
          "[sim][engine]") {
  // The range-only filter averages noise but cannot see the common offset, which dominates this
  // scenario's UWB error: it cuts the max, not the mean.
  sim::PaperScenarioConfig sc;
  sc.seed = 1;
  TagConfig ec;
  ec.use_imu = false;
  const auto run = testing::run_paper(sc, ec);
  const auto uwb = stats::summarize(testing::stop_errors(run, FixSource::Uwb));
  const auto fused = stats::summarize(testing::stop_errors(run, FixSource::Fused));
  INFO("uwb mean " << uwb.mean << " m max " << uwb.max << " m, range-only fused mean " << fused.mean
                   << " m max " << fused.max << " m");
  REQUIRE(fused.n > 1000);
  CHECK(fused.mean <= uwb.mean);
  CHECK(fused.max < 0.9 * uwb.max);
  CHECK_FALSE(run.range_offset.estimated);
}

TEST_CASE("paper scenario, loose coupling: the paper's carries the tag's range offset; with the "
          "offset state it learns it from the drives",
          "[sim][engine]") {
  // A UWB fix hides the common offset (it is already inside the position, shifted by about
  // 1.35 c at the first stop), so the paper's loose filter keeps it: its error stays near the
  // UWB mean. With c a state, the fix model h(p, c) and the IMU's displacements between stops,
  // where the shift per unit c differs, make c observable after a few drives -- but not at the
  // first stop, whose error stays ~1.35 c = 16 cm (docs/fusion.md).
  sim::PaperScenarioConfig sc;
  sc.seed = 2;
  TagConfig paper, with_offset;
  paper.tight_coupling = with_offset.tight_coupling = false;
  paper.estimate_range_offset = false;
  const auto run_p = testing::run_paper(sc, paper);
  const auto run_o = testing::run_paper(sc, with_offset);
  const auto uwb = stats::summarize(testing::stop_errors(run_p, FixSource::Uwb));
  const auto fp = stats::summarize(testing::stop_errors(run_p, FixSource::Fused));
  const auto fo = stats::summarize(testing::stop_errors(run_o, FixSource::Fused));
  INFO("uwb mean " << uwb.mean << " m max " << uwb.max << " m; paper's loose: mean " << fp.mean
                   << " m max " << fp.max << " m; loose with offset state: mean " << fo.mean
                   << " m max " << fo.max << " m, c " << run_o.range_offset.c << " m (truth "
                   << run_o.true_range_offset << " m)");
  CHECK_FALSE(run_p.range_offset.estimated);
  CHECK(fp.mean > 0.7 * uwb.mean);
  CHECK(fp.mean < 1.2 * uwb.mean);
  CHECK(fp.max < 0.9 * uwb.max);
  REQUIRE(run_o.range_offset.estimated);
  CHECK(std::abs(run_o.range_offset.c - run_o.true_range_offset) < 0.015);
  CHECK(fo.mean < 0.1033);  // the paper's fused mean
}

TEST_CASE("paper scenario, tight coupling without the offset state is worse than with it",
          "[sim][engine]") {
  sim::PaperScenarioConfig sc;
  sc.seed = 2;
  TagConfig with, without;
  without.estimate_range_offset = false;
  const auto a = stats::summarize(testing::stop_errors(testing::run_paper(sc, with), FixSource::Fused));
  const auto b = stats::summarize(testing::stop_errors(testing::run_paper(sc, without), FixSource::Fused));
  INFO("with offset state: mean " << a.mean << " m max " << a.max << " m; without: mean " << b.mean
                                  << " m max " << b.max << " m");
  CHECK(b.mean > 0.10);      // the offset (~12 cm) times the stops' sensitivity, ~1
  CHECK(a.mean < 0.25 * b.mean);
}

TEST_CASE("paper scenario: the tag's range offset is found by the end of the first stop",
          "[sim][engine][offset]") {
  // One still point already over-determines (x, y, c) with three anchors in 2D; 15 s at 10 Hz
  // average the noise. First with the per-anchor residuals b_k off, so the truth is exactly the
  // filter's model and its sigma is the yardstick; then with them on (sigma 7 mm, the default):
  // they are not modelled and pull c by their projection on the redundant direction, w^T b /
  // w^T 1 with w the left null vector of the three unit vectors -- at the first stop (0.9, 0.9)
  // w = (-0.895, 1, 1), so sigma 7 mm * |w| / 1.105 = 1.06 cm.
  for (const double bias_sigma : {0.0, 0.007}) {
    for (std::uint64_t seed : {1, 2, 3}) {
      sim::PaperScenarioConfig sc;
      sc.seed = seed;
      sc.range_bias_sigma = bias_sigma;
      const double t_leave = testing::first_departure(sc);
      const auto run = testing::run_paper(sc, TagConfig{}, t_leave);
      const RangeOffsetEstimate& est = run.range_offset;
      const double err = std::abs(est.c - run.true_range_offset);
      INFO("b_k sigma " << 100 * bias_sigma << " cm, seed " << seed << ": at t = " << t_leave
                        << " s the offset is " << 100 * est.c << " +- " << 100 * est.sigma
                        << " cm, truth " << 100 * run.true_range_offset << " cm");
      REQUIRE(est.estimated);
      CHECK(t_leave > 14.0);
      CHECK(est.sigma < 0.01);
      if (bias_sigma == 0.0) {
        CHECK(err < 3.0 * est.sigma);
        CHECK(err < 0.01);
      } else {
        CHECK(err < 3.0 * std::hypot(est.sigma, 0.0106));
      }
    }
  }
}

TEST_CASE("paper scenario: a wrong initial heading converges once the vehicle drives",
          "[sim][engine][convergence]") {
  // Heading is unobservable at rest; the first drive shows it (the IMU predicts the displacement
  // rotated by the heading error, the ranges see the true one). The vehicle starts facing
  // `yaw_deg`; the filter bank starts at 0, 45, ... deg (`hypotheses` of them).
  struct Case {
    double yaw_deg;
    int hypotheses;
    double settle_s;  // after the first departure, the error stays below 10 cm
    double max_err;   // m, over the whole run from the first departure
  };
  for (const Case& c : {Case{45.0, 1, 0.0, 0.10},     // 1.5 sigma of the yaw prior, one filter
                        Case{90.0, 1, 25.0, 0.30},    // 3 sigma: two drives to settle
                        Case{112.5, 8, 0.0, 0.05}}) {  // the default bank, worst case between two
    sim::PaperScenarioConfig sc;
    sc.seed = 1;
    sc.initial_yaw_deg = c.yaw_deg;
    TagConfig ec;
    ec.yaw_hypotheses = c.hypotheses;
    const double t_leave = testing::first_departure(sc);
    const auto run = testing::run_paper(sc, ec);
    double last_bad = 0.0, worst = 0.0;
    for (const Fix& f : run.fixes) {
      if (f.source != FixSource::Fused || f.t < run.truth.front().t || f.t > run.truth.back().t) continue;
      const double e = (f.p - testing::truth_at(run, f.t)).head<2>().norm();
      if (f.t > t_leave) worst = std::max(worst, e);
      if (e >= 0.10) last_bad = f.t;
    }
    INFO("heading " << c.yaw_deg << " deg, " << c.hypotheses << " filter(s): first drive at "
                    << t_leave << " s; error >= 10 cm until " << last_bad
                    << " s; worst error after departure " << worst << " m");
    CHECK(last_bad <= t_leave + c.settle_s);
    CHECK(worst < c.max_err);
  }
}

TEST_CASE("paper scenario with the antenna 16 cm off the IMU: the modelled lever arm keeps the "
          "fused targets, an unmodelled one misses them", "[sim][engine][accuracy]") {
  // The vehicle turns in place at each stop, swinging the antenna through up to 32 cm while the
  // IMU stays put: without the lever arm the filter must explain that with motion it cannot feel.
  const Vec3 lever(0.15, 0.05, 0.0);
  for (std::uint64_t seed : {1u, 2u}) {
    sim::PaperScenarioConfig sc;
    sc.seed = seed;
    sc.lever_arm = lever;
    TagConfig modelled, ignored;
    modelled.ekf.lever_arm = lever;
    const auto with = testing::run_paper(sc, modelled);
    const auto without = testing::run_paper(sc, ignored);
    const auto s_with = stats::summarize(testing::stop_errors(with, FixSource::Fused));
    const auto s_without = stats::summarize(testing::stop_errors(without, FixSource::Fused));
    const auto path_with = stats::summarize(testing::fix_errors(with, FixSource::Fused, false));
    const auto path_without = stats::summarize(testing::fix_errors(without, FixSource::Fused, false));
    INFO("seed " << seed << ": stops mean/max " << 100 * s_with.mean << " / " << 100 * s_with.max
                 << " cm modelled, " << 100 * s_without.mean << " / " << 100 * s_without.max
                 << " cm ignored; whole path rmse " << 100 * path_with.rmse << " vs "
                 << 100 * path_without.rmse << " cm");
    REQUIRE(s_with.n > 1000);
    CHECK(s_with.mean <= 0.05);
    CHECK(s_with.max <= 0.10);
    CHECK(s_without.max > 0.15);
    CHECK(path_with.rmse < 0.5 * path_without.rmse);
  }
}
