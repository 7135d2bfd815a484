// The ranging models against their definitions: geometry plus offsets when noise-free, the NLOS
// excess, outlier / dropout / burst rates within binomial (Poisson) bounds of the configured
// ones, noise growing with distance, the rssi - fp_rssi gap, the TDMA schedule, and the
// anchor-to-anchor ranges.
#include <catch2/catch.hpp>
#include <cmath>
#include <map>

#include "sim_test_util.h"

using namespace uwbfuse::fusion;
using namespace uwbfuse::fusion::sim;
using namespace uwbfuse::fusion::sim::testing;

namespace {

// |k - n p| within 4 standard deviations of a binomial count (deterministic seeds: no flakes; a
// rate off by a few tenths of its value fails).
void check_binomial(std::size_t k, std::size_t n, double p) {
  const double mean = n * p, sd = std::sqrt(n * p * (1.0 - p));
  INFO(k << " of " << n << " (" << static_cast<double>(k) / n << "), configured p = " << p);
  CHECK(std::abs(static_cast<double>(k) - mean) <= 4.0 * sd + 1.0);
}

// Slots of the TDMA schedule with stamps <= duration, as the model defines them.
std::size_t slots(const RangeModelConfig& c, std::size_t n_anchors, double duration) {
  std::size_t n = 0;
  for (std::size_t j = 0;; ++j) {
    const double t = c.first_slot_s + static_cast<double>(j / n_anchors) / c.rate_hz +
                     static_cast<double>(j % n_anchors) / (n_anchors * c.rate_hz);
    if (t > duration + 1e-9) return n;
    ++n;
  }
}

}  // namespace

TEST_CASE("noise-free ranges are the geometric distance plus the configured offsets", "[sim][ranges]") {
  for (const SiteKind kind : kAllKinds) {
    INFO(to_string(kind));
    SiteScenarioConfig c = default_site_config(kind);
    make_noise_free(c);
    c.imu_enabled = false;
    SiteScenario sc(kind, c);
    const Run r = run(kind, c);
    REQUIRE(r.ranges.size() > 1000);
    const auto anchors = sc.anchors();
    const auto offsets = sc.anchor_range_offsets();
    double worst = 0.0;
    for (const auto& e : r.ranges) {
      const double geometric = (sc.truth_at(e.t).p - anchors[e.range.anchor]).norm();
      worst = std::max(worst, std::abs(e.range.d - geometric - offsets[e.range.anchor]));
      CHECK(e.range_truth.link == RangeTruth::Link::Los);
    }
    CHECK(worst < 1e-9);
    // The offsets are c + b_k with b_k in the configured interval.
    for (const double b : offsets) {
      CHECK(b >= c.ranges.common_offset_m + c.ranges.anchor_bias_min_m);
      CHECK(b <= c.ranges.common_offset_m + c.ranges.anchor_bias_max_m);
    }
  }
}

TEST_CASE("NLOS ranges are longer by a positive excess; LOS ones are not", "[sim][ranges]") {
  for (const SiteKind kind : kAllKinds) {
    INFO(to_string(kind));
    SiteScenarioConfig c = default_site_config(kind);
    c.ranges.sigma_m = c.ranges.sigma_per_m = 0.0;
    c.ranges.resolution_m = 0.0;
    c.imu_enabled = false;
    SiteScenario sc(kind, c);
    const Run r = run(kind, c);
    std::size_t nlos = 0;
    for (const auto& e : r.ranges) {
      const double excess = e.range.d - (sc.truth_at(e.t).p - sc.anchors()[e.range.anchor]).norm() -
                            sc.anchor_range_offsets()[e.range.anchor];
      switch (e.range_truth.link) {
        case RangeTruth::Link::Los: CHECK(std::abs(excess) < 1e-9); break;
        case RangeTruth::Link::Outlier:
          ++nlos;
          CHECK(excess >= c.ranges.outlier_min_m - 1e-9);
          break;
        case RangeTruth::Link::Burst:
          ++nlos;
          CHECK(excess >= 0.02 - 1e-9);
          CHECK(excess >= c.ranges.burst_excess_min_m - 5 * c.ranges.burst_jitter_m);
          CHECK(excess <= c.ranges.burst_excess_max_m + 5 * c.ranges.burst_jitter_m);
          break;
      }
    }
    CHECK(nlos > 10);
  }
}

TEST_CASE("outlier, dropout and burst rates match the configured ones", "[sim][ranges]") {
  for (const SiteKind kind : kAllKinds) {
    INFO(to_string(kind));
    SiteScenarioConfig c = default_site_config(kind);
    c.duration_s = 600.0;
    c.imu_enabled = false;
    c.anchor_ranges.enabled = false;
    c.ranges.max_range_m = c.ranges.dropout_ramp_start_m = 1e9;  // only the random dropouts
    SiteScenario sc(kind, c);
    const Run r = run(kind, c);
    const std::size_t n_slots = slots(c.ranges, sc.anchors().size(), sc.duration());
    check_binomial(n_slots - r.ranges.size(), n_slots, c.ranges.dropout_probability);
    std::size_t outside_bursts = 0, outliers = 0;
    for (const auto& e : r.ranges) {
      if (e.range_truth.link == RangeTruth::Link::Burst) continue;
      ++outside_bursts;
      outliers += e.range_truth.link == RangeTruth::Link::Outlier;
    }
    check_binomial(outliers, outside_bursts, c.ranges.outlier_probability);
    // Bursts: a Poisson count; each on one anchor for [min, max] seconds.
    const auto bursts = sc.nlos_bursts();
    const double expected = c.ranges.burst_rate_hz * sc.duration();
    CHECK(std::abs(static_cast<double>(bursts.size()) - expected) <= 4.0 * std::sqrt(expected) + 1.0);
    for (const auto& b : bursts) {
      CHECK(b.t1 - b.t0 >= c.ranges.burst_min_s);
      CHECK(b.t1 - b.t0 <= c.ranges.burst_max_s);
      CHECK(b.excess >= c.ranges.burst_excess_min_m);
      CHECK(b.excess <= c.ranges.burst_excess_max_m);
      CHECK(b.anchor >= 0);
      CHECK(b.anchor < static_cast<int>(sc.anchors().size()));
    }
    // Every range to a burst's anchor inside it is a burst range, and only those.
    for (const auto& e : r.ranges) {
      bool inside = false;
      for (const auto& b : bursts) inside = inside || (b.anchor == e.range.anchor && e.t >= b.t0 && e.t < b.t1);
      CHECK(inside == (e.range_truth.link == RangeTruth::Link::Burst));
    }
  }
}

TEST_CASE("the handheld has 10-13 % outliers and +0.2 to +0.5 m offsets per anchor", "[sim][ranges]") {
  SiteScenarioConfig c = default_site_config(SiteKind::Handheld);
  c.duration_s = 600.0;
  c.imu_enabled = false;
  SiteScenario sc(SiteKind::Handheld, c);
  const Run r = run(SiteKind::Handheld, c);
  std::size_t outliers = 0;
  for (const auto& e : r.ranges) outliers += e.range_truth.link != RangeTruth::Link::Los;
  const double fraction = static_cast<double>(outliers) / r.ranges.size();
  CHECK(fraction > 0.10);
  CHECK(fraction < 0.13);
  for (const double b : sc.anchor_range_offsets()) {
    CHECK(b >= 0.2);
    CHECK(b <= 0.5);
  }
}

TEST_CASE("range noise has the configured sigma, growing with distance", "[sim][ranges]") {
  SiteScenarioConfig c = default_site_config(SiteKind::Hall);
  c.duration_s = 900.0;
  c.imu_enabled = false;
  c.anchor_ranges.enabled = false;
  c.ranges.outlier_probability = c.ranges.burst_rate_hz = 0.0;
  c.ranges.resolution_m = 0.0;
  SiteScenario sc(SiteKind::Hall, c);
  const Run r = run(SiteKind::Hall, c);
  // Residuals in distance bins: the sample sigma against sigma + sigma_per_m * d.
  struct Bin {
    double n = 0, sum2 = 0, sum_model2 = 0;
  };
  Bin near, far;
  for (const auto& e : r.ranges) {
    const double dist = (sc.truth_at(e.t).p - sc.anchors()[e.range.anchor]).norm();
    const double res = e.range.d - dist - sc.anchor_range_offsets()[e.range.anchor];
    const double model = c.ranges.sigma_m + c.ranges.sigma_per_m * dist;
    Bin& b = dist < 10.0 ? near : far;
    if (dist >= 10.0 && dist < 20.0) continue;
    b.n += 1;
    b.sum2 += res * res;
    b.sum_model2 += model * model;
  }
  REQUIRE(near.n > 2000);
  REQUIRE(far.n > 2000);
  const double s_near = std::sqrt(near.sum2 / near.n), s_far = std::sqrt(far.sum2 / far.n);
  CHECK(s_near == Approx(std::sqrt(near.sum_model2 / near.n)).epsilon(0.05));
  CHECK(s_far == Approx(std::sqrt(far.sum_model2 / far.n)).epsilon(0.05));
  CHECK(s_far > 1.3 * s_near);
}

TEST_CASE("rssi - fp_rssi: a few dB in line of sight, 6-15 dB when blocked", "[sim][ranges]") {
  for (const SiteKind kind : {SiteKind::Hall, SiteKind::Handheld}) {
    INFO(to_string(kind));
    SiteScenarioConfig c = default_site_config(kind);
    c.duration_s = 300.0;
    c.imu_enabled = false;
    const Run r = run(kind, c);
    double los_sum = 0, nlos_sum = 0;
    std::size_t los = 0, nlos = 0, los_over_5 = 0;
    for (const auto& e : r.ranges) {
      REQUIRE(std::isfinite(e.range.rssi));
      REQUIRE(std::isfinite(e.range.fp_rssi));
      const double gap = e.range.rssi - e.range.fp_rssi;
      CHECK(gap > 0.0);
      if (e.range_truth.link == RangeTruth::Link::Los) {
        ++los;
        los_sum += gap;
        los_over_5 += gap > 5.0;
      } else {
        ++nlos;
        nlos_sum += gap;
        CHECK(gap >= c.ranges.nlos_gap_min_db - 0.011);
        CHECK(gap <= c.ranges.nlos_gap_max_db + 0.011);
      }
    }
    REQUIRE(nlos > 100);
    CHECK(los_sum / los == Approx(c.ranges.los_gap_mean_db).margin(0.1));
    CHECK(static_cast<double>(los_over_5) / los < 0.01);
    CHECK(nlos_sum / nlos - los_sum / los > 5.0);
  }
}

TEST_CASE("TDMA: one anchor at a time, in turn, each range at its own slot", "[sim][ranges]") {
  for (const SiteKind kind : kAllKinds) {
    INFO(to_string(kind));
    SiteScenarioConfig c = default_site_config(kind);
    c.imu_enabled = false;
    SiteScenario sc(kind, c);
    const Run r = run(kind, c);
    const double N = static_cast<double>(sc.anchors().size());
    bool on_slots = true, distinct = true;
    for (std::size_t i = 0; i < r.ranges.size(); ++i) {
      const double j = (r.ranges[i].t - c.ranges.first_slot_s) * N * c.ranges.rate_hz;
      const double jr = std::round(j);
      on_slots = on_slots && std::abs(j - jr) < 1e-3 &&
                 static_cast<long>(jr) % static_cast<long>(N) == r.ranges[i].range.anchor;
      if (i > 0) distinct = distinct && r.ranges[i].t > r.ranges[i - 1].t;
    }
    CHECK(on_slots);
    CHECK(distinct);
    // About rate_hz per anchor (fewer by the dropouts).
    std::map<int, int> per_anchor;
    for (const auto& e : r.ranges) ++per_anchor[e.range.anchor];
    for (const auto& [k, n] : per_anchor) CHECK(n <= sc.duration() * c.ranges.rate_hz + 1);
  }
}

TEST_CASE("anchor-to-anchor ranges: 1 Hz per pair in line of sight, distance plus the common bias", "[sim][ranges]") {
  for (const SiteKind kind : kAllKinds) {
    INFO(to_string(kind));
    SiteScenarioConfig c = default_site_config(kind);
    c.imu_enabled = false;
    SiteScenario sc(kind, c);
    const Site site = kind == SiteKind::Hall ? hall_site() : Site{};
    for (const auto& [i, j] : sc.anchor_pairs()) {
      CHECK(i < j);
      CHECK((sc.anchors()[i] - sc.anchors()[j]).norm() <= c.anchor_ranges.max_range_m);
      for (const auto& box : site.obstacles) CHECK_FALSE(segment_hits(sc.anchors()[i], sc.anchors()[j], box));
    }
    const std::size_t n = sc.anchors().size();
    if (kind == SiteKind::Hall || kind == SiteKind::Corridor)
      CHECK(sc.anchor_pairs().size() < n * (n - 1) / 2);  // racks, or too far apart
    else
      CHECK(sc.anchor_pairs().size() == n * (n - 1) / 2);

    // Noise-free: exactly |a_i - a_j| + the common bias; per pair about one a second.
    SiteScenarioConfig ideal = c;
    make_ideal(ideal.anchor_ranges);
    const Run r = run(kind, ideal);
    std::map<std::pair<int, int>, int> per_pair;
    for (const auto& e : r.anchor_ranges) {
      const auto& a = e.anchor_range;
      CHECK(a.d == Approx((sc.anchors()[a.from] - sc.anchors()[a.to]).norm() + c.anchor_ranges.common_bias_m)
                       .margin(1e-12));
      ++per_pair[{a.from, a.to}];
    }
    CHECK(per_pair.size() == sc.anchor_pairs().size());
    for (const auto& [pair, count] : per_pair) CHECK(std::abs(count - sc.duration() * c.anchor_ranges.rate_hz) <= 1.0);
  }
}
