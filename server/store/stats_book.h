#pragma once
// Live error statistics per (run, reference point, source), fed by the writer thread.
//
// Memory is bounded two ways:
//  - per key, at most `max_samples_per_key` errors are kept, by reservoir sampling (Vitter's
//    algorithm R, seeded per key so results are reproducible). n, mean, max, rmse and std are exact
//    running values over every error; cep50/cep95 are exact while n <= max_samples_per_key and
//    estimates from the uniform sample beyond it.
//  - at most `max_keys` keys are held; when a new key would exceed that, the key updated least
//    recently is dropped from memory (its last summary stays in the `stats` table).
#include <cstddef>
#include <cstdint>
#include <map>
#include <random>
#include <vector>

#include "fusion/stats/error_stats.h"
#include "server/store/fix_record.h"

namespace uwbfuse::server::store {

struct StatsKey {
  std::int64_t run = 0;
  std::int64_t ref_point = 0;   // 0 = overall
  fusion::FixSource source = fusion::FixSource::Uwb;
  auto operator<=>(const StatsKey&) const = default;
};

struct StatsBookOptions {
  std::size_t max_samples_per_key = 100'000;
  std::size_t max_keys = 4096;
};

class StatsBook {
 public:
  explicit StatsBook(StatsBookOptions options = {});

  // Accumulates a fix whose error is known: ref_point > 0 counts for that point and for overall;
  // ref_point == 0 (truth known, not standing on a named point) counts for overall only. Fixes
  // with ref_point < 0 or a non-finite or negative err are ignored. Returns whether it counted.
  bool add(const FixRecord& fix);

  // The keys changed since the last call, with their current summaries.
  std::vector<std::pair<StatsKey, fusion::stats::ErrorSummary>> take_changed();

  fusion::stats::ErrorSummary summary(const StatsKey& key) const;  // n = 0 if unknown
  std::size_t keys() const { return acc_.size(); }
  std::uint64_t evicted_keys() const { return evicted_; }

 private:
  struct Accumulator {
    std::uint64_t n = 0;
    double mean = 0, m2 = 0, sumsq = 0, max = 0;  // Welford mean/m2: no cancellation for std
    std::vector<double> sample;
    std::mt19937_64 rng;
    std::uint64_t touched = 0;
    bool changed = false;
  };
  void add_to(const StatsKey& key, double err);
  fusion::stats::ErrorSummary summarize(const Accumulator& a) const;
  void evict_one();

  StatsBookOptions opt_;
  std::map<StatsKey, Accumulator> acc_;
  std::uint64_t clock_ = 0;
  std::uint64_t evicted_ = 0;
};

}  // namespace uwbfuse::server::store
