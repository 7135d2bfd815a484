// MovedAnchorMonitor (fusion/survey/moved_anchor_monitor.h) on a simulated five-anchor ceiling
// site ranging its pairs in turn at 1 Hz each: white noise 3 cm, 3 % NLOS excesses (mean 25 cm),
// 2 % dropouts, a common bias of 3 cm. The truth is known here, so each property is checked
// against it: nothing moving never alarms; an anchor moved 0.3 m alarms after hold_s of drift
// (not before), names that anchor and its displacement; a one-pair NLOS burst shorter than
// hold_s and a change of the common bias do not alarm; the alarm clears once the anchor is back.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "fusion/sim/random.h"
#include "fusion/survey/moved_anchor_monitor.h"

using namespace uwbfuse::fusion;
using survey::AnchorRangeResult;
using survey::MonitorState;
using survey::MovedAnchorConfig;
using survey::MovedAnchorMonitor;

namespace {

std::vector<survey::MonitoredAnchor> site() {
  return {{"A0", {0.0, 0.0, 2.5}}, {"A1", {8.0, 0.0, 2.6}}, {"A2", {8.0, 6.0, 2.5}},
          {"A3", {0.0, 6.0, 2.4}}, {"A4", {3.5, 2.5, 2.8}}};
}

struct SimSite {
  std::vector<survey::MonitoredAnchor> surveyed = site();
  double sigma_m = 0.03, nlos_probability = 0.03, nlos_mean_m = 0.25, dropout = 0.02;
  // What actually happens, as functions of time: where anchor k is, the common bias, and any
  // extra excess on one pair (a person standing in its line).
  std::function<Vec3(int k, double t)> where = [this](int k, double) { return surveyed[static_cast<std::size_t>(k)].p; };
  std::function<double(double t)> bias_m = [](double) { return 0.03; };
  std::function<double(int i, int j, double t)> excess_m = [](int, int, double) { return 0.0; };

  // Feeds every pair, in turn, at 1 Hz per pair from t0 to t1; calls each(t) after every range.
  void run(MovedAnchorMonitor& m, double t0, double t1, std::uint64_t seed, const std::function<void(double)>& each) {
    sim::Rng rng(seed);
    const int n = static_cast<int>(surveyed.size());
    const int pairs = n * (n - 1) / 2;
    for (double tb = t0; tb < t1; tb += 1.0) {
      int p = 0;
      for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j, ++p) {
          const double t = tb + p / static_cast<double>(pairs);
          if (rng.uniform() < dropout) continue;
          double d = (where(i, t) - where(j, t)).norm() + bias_m(t) + sigma_m * rng.normal() + excess_m(i, j, t);
          if (rng.uniform() < nlos_probability) d += rng.exponential(nlos_mean_m);
          d = std::round(d * 1000.0) / 1000.0;  // the DW1000 reports mm
          REQUIRE(m.add(t, surveyed[static_cast<std::size_t>(i)].id, surveyed[static_cast<std::size_t>(j)].id, d) ==
                  AnchorRangeResult::Used);
          each(t);
        }
    }
  }
};

struct Seen {
  double first_alarm_t = NAN;
  double first_drift_t = NAN;
  int alarm_evaluations = 0;
  bool drifting_seen = false;
  double longest_drift_s = 0;   // of any pair
};

Seen watch(const MovedAnchorMonitor& m, Seen& s, double t) {
  const auto& st = m.status();
  if (st.state == MonitorState::Alarm) {
    ++s.alarm_evaluations;
    if (std::isnan(s.first_alarm_t)) s.first_alarm_t = t;
  }
  if (st.state == MonitorState::Drifting) {
    s.drifting_seen = true;
    if (std::isnan(s.first_drift_t)) s.first_drift_t = t;
  }
  for (const auto& p : st.pairs) s.longest_drift_s = std::max(s.longest_drift_s, p.drifting_for_s);
  return s;
}

}  // namespace

TEST_CASE("a still site never alarms and its common bias is found", "[moved_anchor]") {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    SimSite sim;
    MovedAnchorMonitor m(sim.surveyed);
    Seen seen;
    sim.run(m, 0.0, 900.0, seed, [&](double t) { watch(m, seen, t); });
    INFO("seed " << seed);
    CHECK(seen.alarm_evaluations == 0);
    CHECK(m.status().counters.alarms_raised == 0);
    CHECK(m.status().state == MonitorState::Ok);
    CHECK(m.status().judged_pairs == 10);
    CHECK(m.status().bias_estimated);
    CHECK(std::abs(m.status().common_bias_m - 0.03) < 0.01);
    CHECK(m.status().counters.used == m.status().counters.received);
  }
}

TEST_CASE("an anchor moved 0.3 m alarms after the hold time, naming it and its displacement", "[moved_anchor]") {
  // Each anchor in turn, moved in its own direction by 0.3 m at t = 100 s.
  const Vec3 moves[] = {{0.3, 0.0, 0.0}, {-0.21, 0.21, 0.0}, {0.0, -0.3, 0.0}, {0.18, 0.24, 0.0}, {-0.26, -0.15, 0.0}};
  const MovedAnchorConfig cfg;
  double worst_latency = 0, best_latency = 1e9, worst_error = 0;
  for (int k = 0; k < 5; ++k) {
    SimSite sim;
    const Vec3 delta = moves[k];
    sim.where = [&sim, k, delta](int a, double t) -> Vec3 {
      return sim.surveyed[static_cast<std::size_t>(a)].p + (a == k && t >= 100.0 ? delta : Vec3::Zero());
    };
    MovedAnchorMonitor m(sim.surveyed, cfg);
    Seen seen;
    sim.run(m, 0.0, 300.0, 40 + static_cast<std::uint64_t>(k), [&](double t) { watch(m, seen, t); });
    INFO("moved A" << k << " by " << delta.transpose());
    const auto& st = m.status();
    REQUIRE(st.state == MonitorState::Alarm);
    const double latency = seen.first_alarm_t - 100.0;
    // The window's median turns after about half a window of moved samples, then hold_s.
    CHECK(latency >= cfg.hold_s);
    CHECK(latency <= cfg.hold_s + cfg.window_s + 2.0);
    CHECK(st.counters.alarms_raised == 1);
    REQUIRE(st.alarm.anchor == k);
    CHECK_FALSE(st.alarm.ambiguous);
    const double error = (st.alarm.displacement_m - delta).norm();
    INFO("estimated " << st.alarm.displacement_m.transpose());
    CHECK(error < 0.05);
    CHECK(st.alarm.explained > 0.9);
    // The pairs it reports are the moved anchor's, largest first, with the geometry's sign.
    REQUIRE(st.alarm.pairs.size() == 4);
    for (int p : st.alarm.pairs) {
      const auto& ps = st.pairs[static_cast<std::size_t>(p)];
      CHECK((ps.i == k || ps.j == k));
      const int j = ps.i == k ? ps.j : ps.i;
      const double want = (sim.surveyed[static_cast<std::size_t>(k)].p + delta - sim.surveyed[static_cast<std::size_t>(j)].p).norm() -
                          ps.surveyed_m;
      CHECK(std::abs(ps.residual_m - want) < 0.03);
    }
    // The pairs not touching it stay within the threshold: the bias is taken from them.
    for (const auto& ps : st.pairs)
      if (ps.i != k && ps.j != k) CHECK_FALSE(ps.drifting);
    worst_latency = std::max(worst_latency, latency);
    best_latency = std::min(best_latency, latency);
    worst_error = std::max(worst_error, error);
  }
  std::printf("moved anchor: alarm latency %.1f..%.1f s after the move (hold %.0f s, window %.0f s), "
              "displacement error <= %.3f m\n", best_latency, worst_latency, cfg.hold_s, cfg.window_s, worst_error);
}

TEST_CASE("a one-pair NLOS burst shorter than the hold time drifts but does not alarm", "[moved_anchor]") {
  for (const double burst_s : {30.0, 45.0, 55.0}) {
    SimSite sim;
    sim.excess_m = [burst_s](int i, int j, double t) { return i == 0 && j == 4 && t >= 100.0 && t < 100.0 + burst_s ? 0.4 : 0.0; };
    MovedAnchorMonitor m(sim.surveyed);
    Seen seen;
    sim.run(m, 0.0, 400.0, 7, [&](double t) { watch(m, seen, t); });
    INFO("burst " << burst_s << " s");
    CHECK(seen.drifting_seen);   // it was seen...
    CHECK(seen.alarm_evaluations == 0);   // ...and not taken for a move
    CHECK(m.status().state == MonitorState::Ok);
  }
  // The same excess for longer than the hold time is indistinguishable from a move of the pair.
  SimSite sim;
  sim.excess_m = [](int i, int j, double t) { return i == 0 && j == 4 && t >= 100.0 && t < 200.0 ? 0.4 : 0.0; };
  MovedAnchorMonitor m(sim.surveyed);
  Seen seen;
  sim.run(m, 0.0, 300.0, 7, [&](double t) { watch(m, seen, t); });
  CHECK(seen.alarm_evaluations > 0);
}

TEST_CASE("a change of the common bias on every pair is not a move", "[moved_anchor]") {
  for (const double step : {0.2, -0.15}) {
    SimSite sim;
    sim.bias_m = [step](double t) { return t < 100.0 ? 0.03 : 0.03 + step; };
    MovedAnchorMonitor m(sim.surveyed);
    Seen seen;
    sim.run(m, 0.0, 400.0, 9, [&](double t) { watch(m, seen, t); });
    INFO("bias step " << step << " m");
    CHECK(seen.alarm_evaluations == 0);
    // While the pairs' windows turn over, some pairs' medians have turned and others not yet.
    CHECK(seen.longest_drift_s < 5.0);
    CHECK(std::abs(m.status().common_bias_m - (0.03 + step)) < 0.01);
  }
}

TEST_CASE("the alarm clears once the anchor is back, and a monitor on the new geometry is quiet", "[moved_anchor]") {
  const MovedAnchorConfig cfg;
  SimSite sim;
  const Vec3 delta{0.0, 0.3, 0.0};
  sim.where = [&sim, delta](int a, double t) -> Vec3 {
    return sim.surveyed[static_cast<std::size_t>(a)].p + (a == 3 && t >= 100.0 && t < 250.0 ? delta : Vec3::Zero());
  };
  MovedAnchorMonitor m(sim.surveyed, cfg);
  double cleared_t = NAN;
  bool was_alarm = false;
  sim.run(m, 0.0, 320.0, 5, [&](double t) {
    const bool alarm = m.status().state == MonitorState::Alarm;
    if (was_alarm && !alarm && std::isnan(cleared_t)) cleared_t = t;
    was_alarm = was_alarm || alarm;
  });
  REQUIRE(was_alarm);
  REQUIRE(std::isfinite(cleared_t));
  CHECK(cleared_t >= 250.0 + cfg.clear_s);
  CHECK(cleared_t <= 250.0 + cfg.window_s + cfg.clear_s + 2.0);
  CHECK_FALSE(m.status().alarm.active);
  CHECK(m.status().alarm.anchor == -1);

  // Re-surveyed: the moved position is now the configured one, and nothing drifts.
  SimSite moved;
  moved.surveyed[3].p += delta;
  MovedAnchorMonitor again(moved.surveyed, cfg);
  Seen seen;
  moved.run(again, 0.0, 200.0, 6, [&](double t) { watch(again, seen, t); });
  CHECK_FALSE(seen.drifting_seen);
  CHECK(again.status().state == MonitorState::Ok);
}

TEST_CASE("a supplied bias and per-pair sigmas are used", "[moved_anchor]") {
  survey::MovedAnchorPriors priors;
  priors.common_bias_m = 0.03;
  priors.pair_sigmas = {{"A0", "A1", 0.2}};
  SimSite sim;
  MovedAnchorMonitor m(sim.surveyed, {}, priors);
  sim.run(m, 0.0, 60.0, 3, [](double) {});
  const auto& st = m.status();
  CHECK_FALSE(st.bias_estimated);
  CHECK(st.common_bias_m == 0.03);
  const auto& p01 = st.pairs[static_cast<std::size_t>(m.pair_index(0, 1))];
  const auto& p02 = st.pairs[static_cast<std::size_t>(m.pair_index(0, 2))];
  // sqrt(pi/2) sigma / sqrt(n), floored at 0.02 m: the 0.2 m pair is well above the floor.
  CHECK(p01.sigma_m == Approx(1.2533 * 0.2 / std::sqrt(p01.samples)).epsilon(1e-3));
  CHECK(p02.sigma_m == Approx(std::max(1.2533 * 0.05 / std::sqrt(p02.samples), 0.02)).epsilon(1e-3));

  // A known bias that is wrong by 0.2 m makes every pair drift (the survey's value is trusted).
  priors.common_bias_m = 0.23;
  MovedAnchorMonitor wrong(sim.surveyed, {}, priors);
  sim.run(wrong, 0.0, 60.0, 3, [](double) {});
  CHECK(wrong.status().state == MonitorState::Drifting);
}

TEST_CASE("bad anchor ranges are refused and counted; the window is bounded", "[moved_anchor]") {
  MovedAnchorConfig cfg;
  cfg.max_samples_per_pair = 16;
  MovedAnchorMonitor m(site(), cfg);
  CHECK(m.add(1.0, "A0", "A9", 3.0) == AnchorRangeResult::UnknownAnchor);
  CHECK(m.add(1.0, "A1", "A1", 3.0) == AnchorRangeResult::SameAnchor);
  CHECK(m.add(1.0, "A0", "A1", NAN) == AnchorRangeResult::BadValue);
  CHECK(m.add(1.0, "A0", "A1", -1.0) == AnchorRangeResult::BadValue);
  CHECK(m.add(INFINITY, "A0", "A1", 8.0) == AnchorRangeResult::BadValue);
  CHECK(m.add(1.0, 0, 7, 8.0) == AnchorRangeResult::UnknownAnchor);
  CHECK(m.add(10.0, "A0", "A1", 8.03) == AnchorRangeResult::Used);
  CHECK(m.add(8.5, "A0", "A1", 8.03) == AnchorRangeResult::OutOfOrder);
  CHECK(m.add(9.5, "A1", "A0", 8.03) == AnchorRangeResult::Used);  // within 1 s, either order
  const auto& c = m.status().counters;
  CHECK(c.received == 9);
  CHECK(c.used == 2);
  CHECK(c.unknown_anchor == 2);
  CHECK(c.same_anchor == 1);
  CHECK(c.bad_value == 3);
  CHECK(c.out_of_order == 1);
  // 100 Hz on one pair: the window holds the newest 16 samples, not 20 s of them.
  for (int k = 0; k < 2000; ++k) m.add(11.0 + k * 0.01, "A0", "A1", 8.03);
  CHECK(m.status().pairs[0].samples == 16);
  CHECK(m.status().state == MonitorState::Ok);
  CHECK(m.status().pairs[0].residual_m == Approx(0.0).margin(1e-9));  // the only pair is its own bias
}
