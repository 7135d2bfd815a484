#pragma once
// The one queue between the sources' reader threads and the fusion thread. Bounded: push never
// blocks (a reader that blocked would let the device's bytes pile up in the kernel and be lost
// without a count). When full, push drops the OLDEST IMU sample in the queue to make room (IMU
// samples come at ~100 Hz and the filter bridges a missing one; range epochs are rarer and each
// corrects the position); only when no IMU sample is queued does it drop the oldest measurement
// of any kind. Every drop is counted against the source that produced the dropped measurement.
// A source whose bytes wait without loss (a file) uses push_when_room instead: it waits for the
// fusion thread rather than dropping, so a recording is ingested whole at the pipeline's pace.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <limits>
#include <mutex>
#include <vector>

#include "drivers/measurement.h"

namespace uwbfuse::pipeline {

struct QueuedMeasurement {
  int source = 0;  // index of the producing source
  drivers::Measurement m;
  // When it happened on the run clock, if its t is on another clock (a JSONL gateway's own
  // stamps, kept as a replay keeps a recording's); NaN: at its t.
  double happened_s = std::numeric_limits<double>::quiet_NaN();
};

struct QueueCounters {
  std::size_t depth = 0, capacity = 0, high_water = 0;
  std::uint64_t pushed = 0;
  std::uint64_t dropped_imu = 0;    // IMU samples dropped to make room
  std::uint64_t dropped_other = 0;  // other measurements dropped (no IMU sample was queued)
};

class MeasurementQueue {
 public:
  MeasurementQueue(std::size_t capacity, int sources);

  // happened_s: see QueuedMeasurement.
  void push(int source, drivers::Measurement m, double happened_s = std::numeric_limits<double>::quiet_NaN());
  // Queues m once there is room; waits at most `timeout` for it. False (m untouched) when the
  // queue stayed full that long; true once queued, or when closed (m is then ignored, as by push).
  bool push_when_room(int source, drivers::Measurement& m, std::chrono::milliseconds timeout,
                      double happened_s = std::numeric_limits<double>::quiet_NaN());
  // Waits up to `timeout` for a measurement; false on timeout, or when closed and empty.
  bool pop(QueuedMeasurement& out, std::chrono::milliseconds timeout);
  // Wakes the consumer; later pushes are ignored, what is queued can still be popped.
  void close();
  bool closed() const;

  QueueCounters counters() const;
  std::uint64_t drops_of(int source) const;  // measurements of `source` dropped for lack of room

 private:
  const std::size_t capacity_;
  mutable std::mutex mu_;
  std::condition_variable ready_;
  std::condition_variable room_;
  int waiting_for_room_ = 0;  // pop signals room_ only when someone waits
  std::deque<QueuedMeasurement> items_;
  std::vector<std::uint64_t> drops_;
  QueueCounters c_;
  bool closed_ = false;
};

}  // namespace uwbfuse::pipeline
