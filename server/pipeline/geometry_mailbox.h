#pragma once
// Anchor, reference-point and antenna-delay changes and arrivals from the REST API (request
// threads) to the thread that owns the engines, without a lock on its hot path: the fusion thread
// reads one atomic flag per loop and takes the lock only when a change is waiting. One slot per
// kind, latest wins (arrivals: one per tag, at most kMaxPendingArrivals tags), so the channel is
// bounded by construction (a burst of PUTs costs one geometry switch, not a queue).
#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "drivers/measurement.h"
#include "server/pipeline/antenna_delays.h"
#include "server/pipeline/reference_tracker.h"

namespace uwbfuse::pipeline {

struct GeometryChange {
  std::optional<std::vector<drivers::AnchorPosition>> anchors;
  std::optional<std::vector<ReferencePointRef>> points;
  std::optional<AntennaDelays> delays;
  // Which point each tag stands on, for the fixes of which run: applied after `points`.
  struct Arrival {
    std::int64_t run = 0;
    std::string tag;
    std::int64_t ref_point = 0;
  };
  std::vector<Arrival> arrivals;
};

struct GeometryCounters {
  std::uint64_t anchor_sets = 0;  // anchor sets posted
  std::uint64_t point_sets = 0;   // reference-point sets posted
  std::uint64_t delay_sets = 0;   // antenna-delay sets posted
  std::uint64_t arrivals = 0;     // arrivals posted
  std::uint64_t superseded = 0;   // posted sets (arrivals of one tag) replaced by a newer one before the fusion thread took them
  std::uint64_t arrivals_dropped = 0;  // arrivals refused: kMaxPendingArrivals tags were waiting already
};

inline constexpr std::size_t kMaxPendingArrivals = 256;

class GeometryMailbox {
 public:
  void post_anchors(std::vector<drivers::AnchorPosition> anchors) {
    std::lock_guard lock(mu_);
    if (slot_.anchors) ++counters_.superseded;
    slot_.anchors = std::move(anchors);
    ++counters_.anchor_sets;
    pending_.store(true, std::memory_order_release);
  }
  void post_points(std::vector<ReferencePointRef> points) {
    std::lock_guard lock(mu_);
    if (slot_.points) ++counters_.superseded;
    slot_.points = std::move(points);
    ++counters_.point_sets;
    pending_.store(true, std::memory_order_release);
  }
  void post_delays(AntennaDelays delays) {
    std::lock_guard lock(mu_);
    if (slot_.delays) ++counters_.superseded;
    slot_.delays = std::move(delays);
    ++counters_.delay_sets;
    pending_.store(true, std::memory_order_release);
  }
  // False (counted) when kMaxPendingArrivals other tags' arrivals wait already.
  bool post_arrival(GeometryChange::Arrival a) {
    std::lock_guard lock(mu_);
    ++counters_.arrivals;
    for (auto& waiting : slot_.arrivals)
      if (waiting.tag == a.tag) {
        ++counters_.superseded;
        waiting = std::move(a);
        pending_.store(true, std::memory_order_release);
        return true;
      }
    if (slot_.arrivals.size() >= kMaxPendingArrivals) {
      ++counters_.arrivals_dropped;
      return false;
    }
    slot_.arrivals.push_back(std::move(a));
    pending_.store(true, std::memory_order_release);
    return true;
  }
  // The fusion thread: cheap when nothing waits.
  bool pending() const { return pending_.load(std::memory_order_acquire); }
  GeometryChange take() {
    std::lock_guard lock(mu_);
    pending_.store(false, std::memory_order_relaxed);
    GeometryChange out = std::move(slot_);
    slot_ = {};
    return out;
  }
  GeometryCounters counters() const {
    std::lock_guard lock(mu_);
    return counters_;
  }

 private:
  mutable std::mutex mu_;
  GeometryChange slot_;
  GeometryCounters counters_;
  std::atomic<bool> pending_{false};
};

}  // namespace uwbfuse::pipeline
