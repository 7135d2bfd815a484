#include "fusion/smoother/tag_smoother.h"

#include <algorithm>
#include <span>

#include "fusion/state/lever_arm.h"

namespace uwbfuse::fusion::smoother {
namespace {

Fix fused_fix(const ImuNode& n, const Vec3& lever) {
  Fix f;
  f.t = n.t;
  f.source = FixSource::Fused;
  f.p = state::antenna_position_at(n.filtered, lever, n.t);
  f.cov = state::antenna_covariance_at(state::ImuState{n.filtered, n.P_filtered}, lever, n.t);
  f.v = n.filtered.v;
  return f;
}

Fix track_fix(const TrackNode& n) {
  Fix f;
  f.t = n.t;
  f.source = FixSource::Fused;
  f.p = n.filtered.segment<3>(filter::RangeTrack::kP);
  f.cov = n.P_filtered.block<3, 3>(filter::RangeTrack::kP, filter::RangeTrack::kP);
  f.v = n.filtered.segment<3>(filter::RangeTrack::kV);
  return f;
}

}  // namespace

TagSmoother::TagSmoother(std::size_t window_bytes)
    : window_bytes_(std::max<std::size_t>(window_bytes, 4 * sizeof(ImuNode))) {}

std::size_t TagSmoother::held_bytes() const {
  return imu_.size() * sizeof(ImuNode) + track_.size() * sizeof(TrackNode) + outputs_.size() * sizeof(Output);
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

void TagSmoother::track_node(const TrackNode& node, bool emits_fix) { add(track_, node, List::Track, emits_fix); }

void TagSmoother::close_window() {
  if (imu_.empty() && track_.empty()) return;
  skipped_ += rts_smooth<ErrorStateModel>(std::span<ImuNode>(imu_));
  skipped_ += rts_smooth<TrackModel>(std::span<TrackNode>(track_));
  for (const Output& o : outputs_) {
    switch (o.list) {
      case List::Imu: ready_.push_back(fused_fix(imu_[o.node], lever_)); break;
      case List::Track: ready_.push_back(track_fix(track_[o.node])); break;
    }
  }
  imu_.clear();
  track_.clear();
  outputs_.clear();
  ++windows_;
}

}  // namespace uwbfuse::fusion::smoother
