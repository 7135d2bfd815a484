#include "server/pipeline/reorder_buffer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "server/pipeline/measurement_fields.h"

namespace uwbfuse::pipeline {

namespace {
// std heap functions build a max-heap; "greater" puts the oldest entry at the front.
struct Later {
  template <class E>
  bool operator()(const E& a, const E& b) const {
    return a.t > b.t || (a.t == b.t && a.seq > b.seq);
  }
};
}  // namespace

ReorderBuffer::ReorderBuffer(std::size_t capacity, double window_s)
    : capacity_(std::max<std::size_t>(1, capacity)),
      window_s_(window_s),
      released_t_(-std::numeric_limits<double>::infinity()) {
  heap_.reserve(capacity_);
  c_.capacity = capacity_;
}

void ReorderBuffer::add(QueuedMeasurement q) {
  double t = time_of(q.m, -std::numeric_limits<double>::infinity());
  if (std::isnan(t)) t = -std::numeric_limits<double>::infinity();  // leaves at once; the engine decides
  if (t < released_t_) ++c_.late;
  const double due = (std::isnan(q.happened_s) ? t : q.happened_s) + window_s_;
  heap_.push_back({t, due, seq_++, std::move(q)});
  std::push_heap(heap_.begin(), heap_.end(), Later{});
}

QueuedMeasurement ReorderBuffer::pop_oldest() {
  std::pop_heap(heap_.begin(), heap_.end(), Later{});
  Entry e = std::move(heap_.back());
  heap_.pop_back();
  released_t_ = std::max(released_t_, e.t);
  return std::move(e.q);
}

ReorderCounters ReorderBuffer::counters() const {
  ReorderCounters c = c_;
  c.waiting = heap_.size();
  return c;
}

}  // namespace uwbfuse::pipeline
