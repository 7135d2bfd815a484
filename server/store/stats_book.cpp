#include "server/store/stats_book.h"

#include <algorithm>
#include <cmath>

namespace uwbfuse::server::store {

StatsBook::StatsBook(StatsBookOptions options) : opt_(options) {
  opt_.max_samples_per_key = std::max<std::size_t>(opt_.max_samples_per_key, 1);
  opt_.max_keys = std::max<std::size_t>(opt_.max_keys, 2);
}

bool StatsBook::add(const FixRecord& fix) {
  if (fix.ref_point < 0 || !std::isfinite(fix.err) || fix.err < 0) return false;
  if (fix.ref_point > 0) add_to({fix.run_id, fix.ref_point, fix.source}, fix.err);
  add_to({fix.run_id, 0, fix.source}, fix.err);
  return true;
}

void StatsBook::add_to(const StatsKey& key, double err) {
  auto it = acc_.find(key);
  if (it == acc_.end()) {
    if (acc_.size() >= opt_.max_keys) evict_one();
    it = acc_.emplace(key, Accumulator{}).first;
    // Seed from the key so the sample (and so the percentiles) are reproducible run to run.
    it->second.rng.seed(static_cast<std::uint64_t>(key.run) * 0x9E3779B97F4A7C15ull ^
                        static_cast<std::uint64_t>(key.ref_point) * 0xBF58476D1CE4E5B9ull ^
                        static_cast<std::uint64_t>(key.source));
  }
  Accumulator& a = it->second;
  ++a.n;
  const double d = err - a.mean;
  a.mean += d / static_cast<double>(a.n);
  a.m2 += d * (err - a.mean);
  a.sumsq += err * err;
  a.max = a.n == 1 ? err : std::max(a.max, err);
  if (a.sample.size() < opt_.max_samples_per_key) {
    a.sample.push_back(err);
  } else {
    // Algorithm R: the i-th error replaces a random slot with probability k / i.
    std::uniform_int_distribution<std::uint64_t> pick(0, a.n - 1);
    const std::uint64_t j = pick(a.rng);
    if (j < a.sample.size()) a.sample[j] = err;
  }
  a.touched = ++clock_;
  a.changed = true;
}

void StatsBook::evict_one() {
  auto oldest = acc_.begin();
  for (auto it = acc_.begin(); it != acc_.end(); ++it)
    if (it->second.touched < oldest->second.touched) oldest = it;
  acc_.erase(oldest);
  ++evicted_;
}

fusion::stats::ErrorSummary StatsBook::summarize(const Accumulator& a) const {
  fusion::stats::ErrorSummary s = fusion::stats::summarize(a.sample);
  if (a.n > a.sample.size()) {
    // The sample gives the percentiles; the exact running values replace the rest.
    const double n = static_cast<double>(a.n);
    s.n = a.n;
    s.mean = a.mean;
    s.max = a.max;
    s.rmse = std::sqrt(a.sumsq / n);
    s.std = std::sqrt(a.m2 / n);  // population std, as fusion::stats::summarize defines it
  }
  return s;
}

std::vector<std::pair<StatsKey, fusion::stats::ErrorSummary>> StatsBook::take_changed() {
  std::vector<std::pair<StatsKey, fusion::stats::ErrorSummary>> out;
  for (auto& [key, a] : acc_) {
    if (!a.changed) continue;
    a.changed = false;
    out.emplace_back(key, summarize(a));
  }
  return out;
}

fusion::stats::ErrorSummary StatsBook::summary(const StatsKey& key) const {
  auto it = acc_.find(key);
  return it == acc_.end() ? fusion::stats::ErrorSummary{} : summarize(it->second);
}

}  // namespace uwbfuse::server::store
