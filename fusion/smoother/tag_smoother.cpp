#include "fusion/smoother/tag_smoother.h"

#include <algorithm>
#include <span>

#include "fusion/ekf/lever_arm.h"

namespace uwbfuse::fusion::smoother {
namespace {

Fix fused_fix(const ImuNode& n, const Vec3& lever) {
  Fix f;
  f.t = n.t;
  f.source = FixSource::Fused;
  f.p = ekf::antenna_position(n.filtered, lever);
  f.cov = ekf::antenna_covariance(ekf::State{n.filtered, n.P_filtered, {}}, lever);
  f.v = n.filtered.v;
  return f;
}

// Both range-only filters' states start [p v].
template <class Node>
Fix range_only_fix(const Node& n) {
  Fix f;
  f.t = n.t;
  f.source = FixSource::Fused;
  f.p = n.filtered.template head<3>();
  f.cov = n.P_filtered.template topLeftCorner<3, 3>();
  f.v = n.filtered.template segment<3>(3);
  return f;
}

}  // namespace

TagSmoother::TagSmoother(std::size_t window_bytes)
    : window_bytes_(std::max<std::size_t>(window_bytes, 4 * sizeof(ImuNode))) {}

std::size_t TagSmoother::held_bytes() const {
  return imu_.size() * sizeof(ImuNode) + range_only_.size() * sizeof(RangeOnlyNode) +
         tight_range_only_.size() * sizeof(TightRangeOnlyNode) + outputs_.size() * sizeof(Output);
}

template <class Node>
void TagSmoother::add(std::vector<Node>& list, const Node& node, List which, bool emits_fix) {
  // Grow by doubling, but never past the window: a list's capacity stays within window_bytes.
  if (list.size() == list.capacity()) {
    const std::size_t cap = window_bytes_ / sizeof(Node) + 1;
    list.reserve(std::min(cap, std::max<std::size_t>(64, 2 * list.capacity())));
  }
  list.push_back(node);
  // The first node of a window has no predecessor here, whatever the filter says.
  if (list.size() == 1) list.back().continues = false;
  if (emits_fix) outputs_.push_back({which, list.size() - 1});
  ++nodes_;
  if (held_bytes() >= window_bytes_) close_window();
}

void TagSmoother::imu_node(const ImuNode& node, bool emits_fix) { add(imu_, node, List::Imu, emits_fix); }

void TagSmoother::range_only_node(const RangeOnlyNode& node, bool emits_fix) {
  add(range_only_, node, List::RangeOnly, emits_fix);
}

void TagSmoother::tight_range_only_node(const TightRangeOnlyNode& node, bool emits_fix) {
  add(tight_range_only_, node, List::TightRangeOnly, emits_fix);
}

void TagSmoother::close_window() {
  if (imu_.empty() && range_only_.empty() && tight_range_only_.empty()) return;
  skipped_ += rts_smooth<ErrorStateModel>(std::span<ImuNode>(imu_));
  skipped_ += rts_smooth<RangeOnlyModel>(std::span<RangeOnlyNode>(range_only_));
  skipped_ += rts_smooth<TightRangeOnlyModel>(std::span<TightRangeOnlyNode>(tight_range_only_));
  for (const Output& o : outputs_) {
    switch (o.list) {
      case List::Imu: ready_.push_back(fused_fix(imu_[o.node], lever_)); break;
      case List::RangeOnly: ready_.push_back(range_only_fix(range_only_[o.node])); break;
      case List::TightRangeOnly: ready_.push_back(range_only_fix(tight_range_only_[o.node])); break;
    }
  }
  imu_.clear();
  range_only_.clear();
  tight_range_only_.clear();
  outputs_.clear();
  ++windows_;
}

}  // namespace uwbfuse::fusion::smoother
