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
  f.cov = ekf::antenna_covariance(ekf::State{n.filtered, n.P_filtered}, lever);
  f.v = n.filtered.v;
  return f;
}

Fix fused_fix(const RangeOnlyNode& n) {
  Fix f;
  f.t = n.t;
  f.source = FixSource::Fused;
  f.p = n.filtered.head<3>();
  f.cov = n.P_filtered.topLeftCorner<3, 3>();
  f.v = n.filtered.tail<3>();
  return f;
}

}  // namespace

TagSmoother::TagSmoother(std::size_t window_bytes)
    : window_bytes_(std::max<std::size_t>(window_bytes, 4 * sizeof(ImuNode))) {}

std::size_t TagSmoother::held_bytes() const {
  return imu_.size() * sizeof(ImuNode) + range_only_.size() * sizeof(RangeOnlyNode) +
         outputs_.size() * sizeof(Output);
}

template <class Node>
void TagSmoother::add(std::vector<Node>& list, const Node& node, bool imu, bool emits_fix) {
  // Grow by doubling, but never past the window: a list's capacity stays within window_bytes.
  if (list.size() == list.capacity()) {
    const std::size_t cap = window_bytes_ / sizeof(Node) + 1;
    list.reserve(std::min(cap, std::max<std::size_t>(64, 2 * list.capacity())));
  }
  list.push_back(node);
  // The first node of a window has no predecessor here, whatever the filter says.
  if (list.size() == 1) list.back().continues = false;
  if (emits_fix) outputs_.push_back({imu, list.size() - 1});
  ++nodes_;
  if (held_bytes() >= window_bytes_) close_window();
}

void TagSmoother::imu_node(const ImuNode& node, bool emits_fix) { add(imu_, node, true, emits_fix); }

void TagSmoother::range_only_node(const RangeOnlyNode& node, bool emits_fix) {
  add(range_only_, node, false, emits_fix);
}

void TagSmoother::close_window() {
  if (imu_.empty() && range_only_.empty()) return;
  skipped_ += rts_smooth<ErrorStateModel>(std::span<ImuNode>(imu_));
  skipped_ += rts_smooth<RangeOnlyModel>(std::span<RangeOnlyNode>(range_only_));
  for (const Output& o : outputs_) ready_.push_back(o.imu ? fused_fix(imu_[o.node], lever_) : fused_fix(range_only_[o.node]));
  imu_.clear();
  range_only_.clear();
  outputs_.clear();
  ++windows_;
}

}  // namespace uwbfuse::fusion::smoother
