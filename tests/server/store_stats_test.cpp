// Live statistics: exact against an independent computation, bounded memory with reservoir
// sampling, and the `stats` table the writer keeps.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "server/store/stats_book.h"
#include "store_test_util.h"

using namespace uwbfuse;
using namespace uwbfuse::server::store;
using fusion::FixSource;
using test::TempDir;

namespace {

// Written independently of fusion::stats: the definitions of docs/api.md and score-fixes.py.
struct Expected {
  double n, mean, max, rmse, std, p50, p95;
};
Expected expected(std::vector<double> e) {
  std::sort(e.begin(), e.end());
  const double n = static_cast<double>(e.size());
  const double mean = std::accumulate(e.begin(), e.end(), 0.0) / n;
  double sq = 0, dev = 0;
  for (double v : e) {
    sq += v * v;
    dev += (v - mean) * (v - mean);
  }
  auto pct = [&](double q) {
    const double k = (n - 1) * q / 100.0;
    const auto lo = static_cast<std::size_t>(std::floor(k)), hi = static_cast<std::size_t>(std::ceil(k));
    return e[lo] + (e[hi] - e[lo]) * (k - std::floor(k));
  };
  return {n, mean, e.back(), std::sqrt(sq / n), std::sqrt(dev / n), pct(50), pct(95)};
}

void check_summary(const fusion::stats::ErrorSummary& s, const Expected& x, double pct_tol = 1e-12) {
  CHECK(static_cast<double>(s.n) == x.n);
  CHECK(s.mean == Approx(x.mean).epsilon(1e-12));
  CHECK(s.max == x.max);
  CHECK(s.rmse == Approx(x.rmse).epsilon(1e-12));
  CHECK(s.std == Approx(x.std).epsilon(1e-9));
  CHECK(s.cep50 == Approx(x.p50).margin(pct_tol));
  CHECK(s.cep95 == Approx(x.p95).margin(pct_tol));
}

server::FixRecord fix_at(std::int64_t run, std::int64_t point, FixSource src, double err) {
  auto f = test::make_fix(run, "T0", src, 1.0, 1);
  f.ref_point = point;
  f.err = err;
  return f;
}

}  // namespace

TEST_CASE("per point and overall summaries match an independent computation", "[store.stats]") {
  StatsBook book;
  std::mt19937_64 rng(7);
  std::gamma_distribution<double> err(2.0, 0.05);  // a positive, skewed error distribution, metres
  std::vector<double> p1, p2, all_uwb, p1_fused;
  for (int i = 0; i < 3000; ++i) {
    const double e = err(rng);
    if (i % 3 == 0) { book.add(fix_at(1, 1, FixSource::Uwb, e)); p1.push_back(e); all_uwb.push_back(e); }
    else if (i % 3 == 1) { book.add(fix_at(1, 2, FixSource::Uwb, e)); p2.push_back(e); all_uwb.push_back(e); }
    else { book.add(fix_at(1, 1, FixSource::Fused, e)); p1_fused.push_back(e); }
  }
  check_summary(book.summary({1, 1, FixSource::Uwb}), expected(p1));
  check_summary(book.summary({1, 2, FixSource::Uwb}), expected(p2));
  check_summary(book.summary({1, 0, FixSource::Uwb}), expected(all_uwb));
  check_summary(book.summary({1, 1, FixSource::Fused}), expected(p1_fused));
  check_summary(book.summary({1, 0, FixSource::Fused}), expected(p1_fused));
  CHECK(book.summary({2, 0, FixSource::Uwb}).n == 0);

  const auto changed = book.take_changed();
  CHECK(changed.size() == 5);
  CHECK(book.take_changed().empty());  // nothing new since
  book.add(fix_at(1, 2, FixSource::Uwb, 0.1));
  CHECK(book.take_changed().size() == 2);  // point 2 and overall
}

TEST_CASE("fixes without a usable error are ignored; ref_point 0 counts for overall only", "[store.stats]") {
  StatsBook book;
  CHECK_FALSE(book.add(fix_at(1, -1, FixSource::Uwb, 0.1)));
  CHECK_FALSE(book.add(fix_at(1, 1, FixSource::Uwb, std::numeric_limits<double>::quiet_NaN())));
  CHECK_FALSE(book.add(fix_at(1, 1, FixSource::Uwb, std::numeric_limits<double>::infinity())));
  CHECK_FALSE(book.add(fix_at(1, 1, FixSource::Uwb, -0.1)));
  CHECK(book.keys() == 0);
  CHECK(book.add(fix_at(1, 0, FixSource::Uwb, 0.2)));
  CHECK(book.keys() == 1);
  CHECK(book.summary({1, 0, FixSource::Uwb}).n == 1);
}

TEST_CASE("beyond the sample bound: n/mean/max/rmse/std stay exact, percentiles are close", "[store.stats]") {
  StatsBook book({.max_samples_per_key = 2000, .max_keys = 16});
  std::vector<double> all;
  std::mt19937_64 rng(11);
  std::lognormal_distribution<double> err(-2.0, 0.5);
  for (int i = 0; i < 60'000; ++i) {
    // A drifting error (worse late in the run): a sample that kept only early or late errors fails.
    const double e = err(rng) * (1.0 + i / 60'000.0);
    all.push_back(e);
    book.add(fix_at(1, 3, FixSource::Fused, e));
  }
  const auto x = expected(all);
  const auto s = book.summary({1, 3, FixSource::Fused});
  CHECK(s.n == all.size());
  CHECK(s.mean == Approx(x.mean).epsilon(1e-12));
  CHECK(s.max == x.max);
  CHECK(s.rmse == Approx(x.rmse).epsilon(1e-12));
  CHECK(s.std == Approx(x.std).epsilon(1e-9));
  // A uniform sample of 2000: the median's rank error is ~sqrt(0.25/2000) = 1.1 % of n; allow 5 %
  // of the quantile value (the density near the median is high, so this is several sigma).
  CHECK(s.cep50 == Approx(x.p50).epsilon(0.05));
  CHECK(s.cep95 == Approx(x.p95).epsilon(0.08));
  CHECK(s.cep50 != x.p50);  // it really is the sample, not the full set
}

TEST_CASE("the number of keys held is bounded", "[store.stats]") {
  StatsBook book({.max_samples_per_key = 10, .max_keys = 4});
  for (int run = 1; run <= 5; ++run) book.add(fix_at(run, 0, FixSource::Uwb, 0.1));
  CHECK(book.keys() == 4);
  CHECK(book.evicted_keys() == 1);
  CHECK(book.summary({1, 0, FixSource::Uwb}).n == 0);  // the least recently updated went
  CHECK(book.summary({5, 0, FixSource::Uwb}).n == 1);
}

TEST_CASE("the writer keeps the stats table up to date per batch", "[store.stats]") {
  TempDir dir;
  SqliteStore store(test::options_for(dir));
  const auto run = store.begin_run("s", 0, "{}");
  std::vector<double> p1_uwb, all_uwb, p2_fused;
  for (int i = 0; i < 500; ++i) {
    const double e = 0.01 * (i % 17) + 0.001 * i;
    const std::int64_t point = i % 2 ? 1 : 2;
    const auto src = i % 5 == 0 ? FixSource::Fused : FixSource::Uwb;
    store.submit(fix_at(run, point, src, e));
    if (src == FixSource::Uwb) {
      all_uwb.push_back(e);
      if (point == 1) p1_uwb.push_back(e);
    } else if (point == 2) {
      p2_fused.push_back(e);
    }
    if (i == 250) store.flush();  // two or more batches: later ones must update, not duplicate
  }
  store.submit(fix_at(run, -1, FixSource::Uwb, 5.0));  // unknown point: not counted
  store.flush();
  const auto rows = store.stats(run);
  auto find = [&](std::int64_t point, FixSource src) -> const StatRow* {
    for (const auto& r : rows)
      if (r.ref_point == point && r.source == src) return &r;
    return nullptr;
  };
  REQUIRE(find(1, FixSource::Uwb));
  REQUIRE(find(0, FixSource::Uwb));
  REQUIRE(find(2, FixSource::Fused));
  check_summary(find(1, FixSource::Uwb)->summary, expected(p1_uwb));
  check_summary(find(0, FixSource::Uwb)->summary, expected(all_uwb));
  check_summary(find(2, FixSource::Fused)->summary, expected(p2_fused));
  CHECK(rows.size() == 6);  // points 1, 2 and overall, for both sources
  CHECK(store.stats(run + 1).empty());
}
