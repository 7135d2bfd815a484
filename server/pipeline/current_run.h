#pragma once
// The run fixes and measurements are written to now. It changes while serving (POST /api/v1/runs
// starts a new one): the request thread sets it, the fusion thread reads it for every fix, so it
// is one atomic and nothing waits.
#include <atomic>
#include <cstdint>

namespace uwbfuse::pipeline {

class CurrentRun {
 public:
  explicit CurrentRun(std::int64_t id = 0) : id_(id) {}
  std::int64_t id() const { return id_.load(std::memory_order_relaxed); }
  void set(std::int64_t id) { id_.store(id, std::memory_order_relaxed); }

 private:
  std::atomic<std::int64_t> id_;
};

}  // namespace uwbfuse::pipeline
