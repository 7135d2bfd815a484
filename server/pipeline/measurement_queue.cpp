#include "server/pipeline/measurement_queue.h"

#include <algorithm>
#include <variant>

namespace uwbfuse::pipeline {

MeasurementQueue::MeasurementQueue(std::size_t capacity, int sources)
    : capacity_(std::max<std::size_t>(1, capacity)), drops_(static_cast<std::size_t>(std::max(0, sources)), 0) {
  c_.capacity = capacity_;
}

void MeasurementQueue::push(int source, drivers::Measurement m, double happened_s) {
  bool was_empty = false;
  {
    std::lock_guard lock(mu_);
    if (closed_) return;
    was_empty = items_.empty();
    if (items_.size() >= capacity_) {
      // Linear scan only when full, which a healthy run never is.
      auto victim = std::find_if(items_.begin(), items_.end(), [](const QueuedMeasurement& q) {
        return std::holds_alternative<drivers::ImuReport>(q.m);
      });
      if (victim != items_.end()) {
        ++c_.dropped_imu;
      } else {
        victim = items_.begin();
        ++c_.dropped_other;
      }
      if (const auto s = static_cast<std::size_t>(victim->source); s < drops_.size()) ++drops_[s];
      items_.erase(victim);
    }
    items_.push_back({source, std::move(m), happened_s});
    ++c_.pushed;
    c_.high_water = std::max(c_.high_water, items_.size());
  }
  // One consumer, which waits only on an empty queue: waking it for every push cost a futex call
  // and a context switch per measurement (perf: a fifth of the ingest on one core).
  if (was_empty) ready_.notify_one();
}

bool MeasurementQueue::push_when_room(int source, drivers::Measurement& m, std::chrono::milliseconds timeout,
                                      double happened_s) {
  bool was_empty = false;
  {
    std::unique_lock lock(mu_);
    ++waiting_for_room_;
    const bool room = room_.wait_for(lock, timeout, [this] { return closed_ || items_.size() < capacity_; });
    --waiting_for_room_;
    if (!room) return false;
    if (closed_) return true;
    was_empty = items_.empty();
    items_.push_back({source, std::move(m), happened_s});
    ++c_.pushed;
    c_.high_water = std::max(c_.high_water, items_.size());
  }
  if (was_empty) ready_.notify_one();
  return true;
}

bool MeasurementQueue::pop(QueuedMeasurement& out, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  if (!ready_.wait_for(lock, timeout, [this] { return !items_.empty() || closed_; })) return false;
  if (items_.empty()) return false;
  out = std::move(items_.front());
  items_.pop_front();
  // A waiting producer is woken once half the queue is free, not for every slot: one wake-up per
  // capacity/2 measurements instead of a ping-pong per measurement.
  if (waiting_for_room_ > 0 && items_.size() <= capacity_ / 2) room_.notify_all();
  return true;
}

void MeasurementQueue::close() {
  {
    std::lock_guard lock(mu_);
    closed_ = true;
  }
  ready_.notify_all();
  room_.notify_all();
}

bool MeasurementQueue::closed() const {
  std::lock_guard lock(mu_);
  return closed_;
}

QueueCounters MeasurementQueue::counters() const {
  std::lock_guard lock(mu_);
  QueueCounters c = c_;
  c.depth = items_.size();
  return c;
}

std::uint64_t MeasurementQueue::drops_of(int source) const {
  std::lock_guard lock(mu_);
  const auto s = static_cast<std::size_t>(source);
  return s < drops_.size() ? drops_[s] : 0;
}

}  // namespace uwbfuse::pipeline
