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
  // With the table's known setup (the tag's height, calibrated anchors) the common range offset
  // is observable from the first stop and the fused error is the ranges' noise averaged.
  for (std::uint64_t seed : {1, 2, 3}) {
    sim::PaperScenarioConfig sc;
    sc.seed = seed;
    const auto run = testing::run_paper(sc, sim::paper_tag_config());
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
    // Fused: far below the paper's EKF. The worst fix is the track's first second, while it
    // still trades position against the unknown offset (seed 3: 10.0 cm at a reported
    // sqrt(sxx + syy) of 5 cm, t = 1.4 s); after that the stops stay within 5 cm.
    CHECK(fused.mean <= 0.03);
    CHECK(fused.max <= 0.11);
    CHECK(run.counters.bad_epochs == 0);
    CHECK(run.counters.bad_imu == 0);
    // The offset the filter found is the simulator's (the per-anchor residuals, sigma 7 mm, pull
    // it by their projection on the redundant direction, about 1 cm).
    REQUIRE(run.range_offset.estimated);
    CHECK(std::abs(run.range_offset.c - run.true_range_offset) < 0.02);
  }
}

TEST_CASE("paper scenario with the estimator's defaults (height unknown): still within the target",
          "[sim][engine][accuracy]") {
  // Three coplanar anchors leave the height and the offset trading against each other: the
  // horizontal error is what that trade costs at the stops, bounded by the target.
  sim::PaperScenarioConfig sc;
  sc.seed = 1;
  const auto run = testing::run_paper(sc, TagConfig{});
  const auto uwb = stats::summarize(testing::stop_errors(run, FixSource::Uwb));
  const auto fused = stats::summarize(testing::stop_errors(run, FixSource::Fused));
  INFO("uwb mean " << 100 * uwb.mean << " cm; fused mean " << 100 * fused.mean << " cm max " << 100 * fused.max << " cm");
  REQUIRE(fused.n > 1000);
  CHECK(fused.mean <= 0.05);
  CHECK(fused.max <= 0.15);
  CHECK(fused.mean < 0.5 * uwb.mean);
}

TEST_CASE("paper scenario without IMU: the range-only track still emits fused fixes, better than UWB",
          "[sim][engine]") {
  sim::PaperScenarioConfig sc;
  sc.seed = 1;
  TagConfig ec = sim::paper_tag_config();
  ec.use_imu = false;
  const auto run = testing::run_paper(sc, ec);
  const auto uwb = stats::summarize(testing::stop_errors(run, FixSource::Uwb));
  const auto fused = stats::summarize(testing::stop_errors(run, FixSource::Fused));
  INFO("uwb mean " << uwb.mean << " m max " << uwb.max << " m, range-only fused mean " << fused.mean
                   << " m max " << fused.max << " m");
  REQUIRE(fused.n > 1000);
  CHECK(fused.mean <= 0.5 * uwb.mean);
  CHECK(fused.max < 0.9 * uwb.max);
  CHECK(run.counters.imu_starts == 0);
}

TEST_CASE("paper scenario without the offset state is worse than with it", "[sim][engine]") {
  sim::PaperScenarioConfig sc;
  sc.seed = 2;
  TagConfig with = sim::paper_tag_config(), without = sim::paper_tag_config();
  without.estimate_range_offset = false;
  const auto run_b = testing::run_paper(sc, without);
  const auto a = stats::summarize(testing::stop_errors(testing::run_paper(sc, with), FixSource::Fused));
  const auto b = stats::summarize(testing::stop_errors(run_b, FixSource::Fused));
  INFO("with offset state: mean " << a.mean << " m max " << a.max << " m; without: mean " << b.mean
                                  << " m max " << b.max << " m");
  CHECK_FALSE(run_b.range_offset.estimated);
  // The per-anchor bias states absorb part of the offset (their prior is 1 cm against a ~12 cm
  // offset): the rest still shows in the fixes.
  CHECK(b.mean > 0.03);
  CHECK(a.mean < 0.5 * b.mean);
}

TEST_CASE("paper scenario: the tag's range offset is found by the end of the first stop",
          "[sim][engine][offset]") {
  // One still point at a known height over-determines (x, y, c) with three anchors; 15 s at 10 Hz
  // average the noise. First with the per-anchor residuals b_k off, so the truth is exactly the
  // filter's model and its sigma is the yardstick; then with them on (sigma 7 mm, the default):
  // they pull c by their projection on the redundant direction, w^T b / w^T 1 with w the left
  // null vector of the three unit vectors -- at the first stop (0.9, 0.9) w = (-0.895, 1, 1), so
  // sigma 7 mm * |w| / 1.105 = 1.06 cm.
  for (const double bias_sigma : {0.0, 0.007}) {
    for (std::uint64_t seed : {1, 2, 3}) {
      sim::PaperScenarioConfig sc;
      sc.seed = seed;
      sc.range_bias_sigma = bias_sigma;
      const double t_leave = testing::first_departure(sc);
      const auto run = testing::run_paper(sc, sim::paper_tag_config(), t_leave);
      const RangeOffsetEstimate& est = run.range_offset;
      const double err = std::abs(est.c - run.true_range_offset);
      INFO("b_k sigma " << 100 * bias_sigma << " cm, seed " << seed << ": at t = " << t_leave
                        << " s the offset is " << 100 * est.c << " +- " << 100 * est.sigma
                        << " cm, truth " << 100 * run.true_range_offset << " cm");
      REQUIRE(est.estimated);
      CHECK(t_leave > 14.0);
      CHECK(est.sigma < 0.02);
      if (bias_sigma == 0.0) {
        CHECK(err < 3.0 * est.sigma);
        CHECK(err < 0.02);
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
  for (const Case& c : {Case{45.0, 1, 5.0, 0.15},     // 1.5 sigma of the yaw prior, one filter
                        Case{112.5, 8, 0.0, 0.10}}) {  // the default bank, worst case between two
    sim::PaperScenarioConfig sc;
    sc.seed = 1;
    sc.initial_yaw_deg = c.yaw_deg;
    TagConfig ec = sim::paper_tag_config();
    ec.heading.hypotheses = c.hypotheses;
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
          "fused targets", "[sim][engine][accuracy]") {
  // The vehicle turns in place at each stop, swinging the antenna through up to 32 cm while the
  // IMU stays put: without the lever arm the filter must explain that with motion it cannot feel.
  const Vec3 lever(0.15, 0.05, 0.0);
  for (std::uint64_t seed : {1u, 2u}) {
    sim::PaperScenarioConfig sc;
    sc.seed = seed;
    sc.lever_arm = lever;
    TagConfig modelled = sim::paper_tag_config(), ignored = sim::paper_tag_config();
    modelled.imu.lever_arm = lever;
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
    CHECK(s_with.mean <= 0.03);
    CHECK(s_with.max <= 0.10);
    CHECK(path_with.rmse < path_without.rmse);
  }
}
