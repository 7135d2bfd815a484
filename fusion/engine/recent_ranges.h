#pragma once
// The tag's last ranges (a fixed ring): what a track starts or restarts from.
#include <array>

#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::engine {

struct RecentRange {
  double t = 0.0;    // s
  int anchor = 0;    // engine anchor index
  int slot = -1;     // bias slot, -1: none
  double d = 0.0;    // m, as measured
  double sigma = 0;  // m, diagnostics included
};

class RecentRanges {
 public:
  static constexpr int kCapacity = 32;

  void add(const RecentRange& r) {
    ring_[head_] = r;
    head_ = (head_ + 1) % kCapacity;
    if (n_ < kCapacity) ++n_;
  }
  void clear() { n_ = head_ = 0; }
  int size() const { return n_; }
  // i = 0 is the newest.
  const RecentRange& newest(int i) const { return ring_[(head_ - 1 - i + 2 * kCapacity) % kCapacity]; }

 private:
  std::array<RecentRange, kCapacity> ring_{};
  int head_ = 0, n_ = 0;
};

}  // namespace uwbfuse::fusion::engine
