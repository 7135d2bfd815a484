#pragma once
// Merges the sources' streams into time order before the engines see them. Each stream is in
// order on its own, but a UWB line and an IMU frame stamped 5 ms apart can arrive the other way
// round (different cables, buffers, line lengths), and a gateway may send its IMU batch before
// the ranges of the same 100 ms; the engine drops a measurement older than the tag's last one.
// So measurements wait here, ordered by their time t, until the run clock is `window_s` past when
// each happened (its due time: QueuedMeasurement::happened_s, which is t unless t is a gateway's
// own clock), and leave oldest first. Bounded: when `capacity` are waiting, the oldest leaves at
// once (counted as `forced`). A measurement older than one already released is passed on anyway
// (counted as `late`); the engine then decides (it drops it and counts it as out of order).
#include <cstdint>
#include <vector>

#include "server/pipeline/measurement_queue.h"

namespace uwbfuse::pipeline {

struct ReorderCounters {
  std::size_t waiting = 0, capacity = 0;
  std::uint64_t forced = 0;  // released early because the buffer was full
  std::uint64_t late = 0;    // arrived after a newer measurement had been released
};

class ReorderBuffer {
 public:
  ReorderBuffer(std::size_t capacity, double window_s);

  // Adds one; if the buffer was full, first releases the oldest into `emit`.
  template <class Emit>
  void push(QueuedMeasurement q, Emit&& emit) {
    if (heap_.size() >= capacity_) {
      ++c_.forced;
      emit(pop_oldest());
    }
    add(std::move(q));
  }

  // Releases, oldest first, while the oldest is due (it happened at most now_s - window_s). One
  // behind it that is due already waits for it: a source's t and happened_s rise together.
  template <class Emit>
  void release_due(double now_s, Emit&& emit) {
    while (!heap_.empty() && heap_.front().due <= now_s) emit(pop_oldest());
  }

  // Releases everything (end of run).
  template <class Emit>
  void drain(Emit&& emit) {
    while (!heap_.empty()) emit(pop_oldest());
  }

  ReorderCounters counters() const;
  double window_s() const { return window_s_; }

 private:
  struct Entry {
    double t;    // the order
    double due;  // when it may leave, on the run clock
    std::uint64_t seq;  // arrival order breaks ties, so equal times keep their order
    QueuedMeasurement q;
  };
  void add(QueuedMeasurement q);
  QueuedMeasurement pop_oldest();

  std::size_t capacity_;
  double window_s_;
  std::vector<Entry> heap_;
  std::uint64_t seq_ = 0;
  double released_t_;
  ReorderCounters c_;
};

}  // namespace uwbfuse::pipeline
