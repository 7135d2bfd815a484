// Determinism and ordering of every site scenario: the same seed gives the same event stream bit
// for bit, another seed a different one; events come in time order (ties: truth, imu, range,
// anchor range); models draw from separate streams, so switching one off leaves the others alone.
#include <catch2/catch.hpp>
#include <cstring>

#include "sim_test_util.h"

using namespace uwbfuse::fusion;
using namespace uwbfuse::fusion::sim;
using namespace uwbfuse::fusion::sim::testing;

namespace {

bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }  // NaN == NaN too
bool same(const Vec3& a, const Vec3& b) { return std::memcmp(a.data(), b.data(), sizeof(double) * 3) == 0; }

bool same(const SiteEvent& a, const SiteEvent& b) {
  if (a.kind != b.kind || !same(a.t, b.t)) return false;
  switch (a.kind) {
    case SiteEvent::Kind::Truth: return same(a.truth.p, b.truth.p) && same(a.truth.v, b.truth.v);
    case SiteEvent::Kind::Imu: return same(a.imu.acc, b.imu.acc) && same(a.imu.gyro, b.imu.gyro);
    case SiteEvent::Kind::Range:
      return a.range.anchor == b.range.anchor && same(a.range.d, b.range.d) && same(a.range.rssi, b.range.rssi) &&
             same(a.range.fp_rssi, b.range.fp_rssi);
    case SiteEvent::Kind::AnchorRange:
      return a.anchor_range.from == b.anchor_range.from && a.anchor_range.to == b.anchor_range.to &&
             same(a.anchor_range.d, b.anchor_range.d);
  }
  return false;
}

bool same(const std::vector<SiteEvent>& a, const std::vector<SiteEvent>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!same(a[i], b[i])) return false;
  return true;
}

}  // namespace

TEST_CASE("same seed: identical event streams; another seed: different ones", "[sim][determinism]") {
  for (const SiteKind kind : kAllKinds) {
    INFO(to_string(kind));
    SiteScenarioConfig c = default_site_config(kind);
    c.seed = 7;
    const Run a = run(kind, c), b = run(kind, c);
    CHECK(same(a.all, b.all));
    c.seed = 8;
    const Run d = run(kind, c);
    CHECK_FALSE(same(a.ranges, d.ranges));
    CHECK_FALSE(same(a.imu, d.imu));
    CHECK_FALSE(same(a.truth, d.truth));  // the path is drawn from the seed too
  }
}

TEST_CASE("events in time order, ties truth < imu < range < anchor range, none after the end", "[sim][determinism]") {
  for (const SiteKind kind : kAllKinds) {
    INFO(to_string(kind));
    const SiteScenarioConfig c = default_site_config(kind);
    const Run r = run(kind, c);
    const double duration = SiteScenario(kind, c).duration();
    bool ordered = true;
    for (std::size_t i = 1; i < r.all.size(); ++i) {
      const auto& p = r.all[i - 1];
      const auto& e = r.all[i];
      if (e.t < p.t || (e.t == p.t && e.kind < p.kind)) ordered = false;
    }
    CHECK(ordered);
    CHECK(r.all.front().t >= 0.0);
    CHECK(r.all.back().t <= duration);
    // Truth at 50 Hz from t = 0 to the end.
    CHECK(static_cast<double>(r.truth.size()) == std::floor(duration * c.truth_rate_hz + 1e-9) + 1.0);
    for (std::size_t i = 0; i < r.truth.size(); i += 997) CHECK(r.truth[i].t == Approx(i / c.truth_rate_hz));
  }
}

TEST_CASE("the models draw from their own streams: switching one off leaves the others unchanged", "[sim][determinism]") {
  for (const SiteKind kind : kAllKinds) {
    INFO(to_string(kind));
    const SiteScenarioConfig c = default_site_config(kind);
    const Run base = run(kind, c);
    SiteScenarioConfig no_imu = c;
    no_imu.imu_enabled = false;
    const Run a = run(kind, no_imu);
    CHECK(a.imu.empty());
    CHECK(same(a.ranges, base.ranges));
    CHECK(same(a.truth, base.truth));
    CHECK(same(a.anchor_ranges, base.anchor_ranges));
    SiteScenarioConfig no_anchor_ranges = c;
    no_anchor_ranges.anchor_ranges.enabled = false;
    const Run b = run(kind, no_anchor_ranges);
    CHECK(b.anchor_ranges.empty());
    CHECK(same(b.ranges, base.ranges));
    CHECK(same(b.imu, base.imu));
    // Less dropout: the ranges that were there before are still there, unchanged.
    SiteScenarioConfig fewer_drops = c;
    fewer_drops.ranges.dropout_probability = 0.0;
    const Run d = run(kind, fewer_drops);
    std::size_t j = 0, kept = 0;
    for (const auto& e : base.ranges) {
      while (j < d.ranges.size() && d.ranges[j].t < e.t) ++j;
      if (j < d.ranges.size() && same(d.ranges[j], e)) ++kept;
    }
    CHECK(kept == base.ranges.size());
    CHECK(d.ranges.size() > base.ranges.size());
  }
}
