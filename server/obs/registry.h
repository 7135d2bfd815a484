#pragma once
// The process's counters and gauges: each owner registers one collector (a function that reads
// its snapshot into Samples) or one of the typed values below, once, at start; every scrape of
// /metrics and every /health answer calls snapshot(), which checks the declarations.
#include <atomic>
#include <functional>
#include <mutex>
#include <vector>

#include "server/obs/metric.h"

namespace uwbfuse::obs {

// A count owned by the registry's user (an API's answers, say): incremented anywhere, lock-free.
class Counter {
 public:
  void inc(std::uint64_t n = 1) { v_.fetch_add(n, std::memory_order_relaxed); }
  std::uint64_t value() const { return v_.load(std::memory_order_relaxed); }

 private:
  std::atomic<std::uint64_t> v_{0};
};

class Gauge {
 public:
  void set(double v) { v_.store(v, std::memory_order_relaxed); }
  double value() const { return v_.load(std::memory_order_relaxed); }

 private:
  std::atomic<double> v_{0.0};
};

class Registry {
 public:
  // Called on each snapshot, on the scraping thread: must not block (read a published copy).
  using Collector = std::function<void(Samples&)>;
  void add(Collector collector);
  // `value` must outlive the registry.
  void add(const Metric& m, const Counter& value, Labels labels = {});
  void add(const Metric& m, const Gauge& value, Labels labels = {});

  // Every collector's samples. Throws std::invalid_argument naming the problem when a name or
  // label is malformed, a counter does not end in _total, a unit is not in the name, or one name
  // has two declarations (a family declared twice) -- programming errors, answered 500.
  Samples snapshot() const;

 private:
  mutable std::mutex mu_;
  std::vector<Collector> collectors_;
};

// The checks snapshot() applies, for one set of samples.
void check_samples(const Samples& s);

}  // namespace uwbfuse::obs
