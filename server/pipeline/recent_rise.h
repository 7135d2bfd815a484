#pragma once
// Whether a cumulative loss counter rose lately: health stays `degraded` while measurements are
// being lost and recovers once they no longer are, instead of carrying one burst's count forever.
// Polled (each health request): a rise is seen at the first look after it.
#include <cstdint>
#include <limits>

namespace uwbfuse::pipeline {

class RecentRise {
 public:
  static constexpr double kHoldS = 60.0;

  // total: the counter's value now; now_s: a monotonic clock (s). Returns how much it rose in the
  // rises of which the latest was at most kHoldS ago (each within kHoldS of the next), 0 otherwise.
  std::uint64_t rise(std::uint64_t total, double now_s) {
    if (total > last_total_) {
      if (now_s - last_rise_s_ > kHoldS) rose_ = 0;
      rose_ += total - last_total_;
      last_rise_s_ = now_s;
    }
    last_total_ = total;
    return now_s - last_rise_s_ <= kHoldS ? rose_ : 0;
  }

 private:
  std::uint64_t last_total_ = 0;
  std::uint64_t rose_ = 0;
  double last_rise_s_ = -std::numeric_limits<double>::infinity();
};

}  // namespace uwbfuse::pipeline
