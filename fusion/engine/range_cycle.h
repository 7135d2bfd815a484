#pragma once
// Regroups ranges that arrive one anchor at a time (each with its own time stamp, as a tag that
// polls its anchors in turn reports them) into ranging cycles, so the per-epoch UWB-only solver
// still gets one problem per cycle. A cycle closes when it holds every anchor, when an anchor
// repeats, or when it would span more than `max_span` seconds. Fixed size: no allocation.
#include <span>

#include "fusion/multilateration/geometry.h"

namespace uwbfuse::fusion::engine {

class RangeCycle {
 public:
  explicit RangeCycle(double max_span = 0.2) : max_span_(max_span) {}

  // Adds one epoch's (valid, gathered) ranges. Returns true when a cycle closed; `out` then holds
  // its problem and `t_out` the time of its last range (s).
  bool add(const RangeEpoch& e, std::span<const Vec3> anchors, multilateration::Problem& out, double& t_out);

 private:
  void close(multilateration::Problem& out, double& t_out);

  double max_span_;
  int n_ = 0;
  double t_first_ = 0.0, t_last_ = 0.0;
  std::array<Range, kMaxAnchors> ranges_{};
  std::array<Vec3, kMaxAnchors> anchor_pos_{};
};

}  // namespace uwbfuse::fusion::engine
