#include "server/pipeline/fusion_liveness.h"

#include <cmath>

namespace uwbfuse::pipeline {

void FusionLiveness::update(const FusionCounters& c, Clock::time_point now) {
  // Every report that reached the stage, whatever became of it: an epoch whose anchors are all
  // unknown still means the devices are ranging.
  const std::uint64_t ranges = c.range_epochs + c.before_anchors + c.unknown_anchor;
  // Ranges first: an ok fix in the same interval came from them, and clears them.
  if (ranges > ranges_seen_) {
    reports_since_fix_ += ranges - ranges_seen_;
    ranges_seen_ = ranges;
    last_range_ = now;
    if (!stall_since_) stall_since_ = now;
  }
  if (c.fixes > fixes_seen_) {
    untrusted_since_ok_ += c.fixes - fixes_seen_;
    fixes_seen_ = c.fixes;
  }
  if (c.fixes_ok > fixes_ok_seen_) {
    fixes_ok_seen_ = c.fixes_ok;
    untrusted_since_ok_ = 0;
    stall_since_.reset();
    reports_since_fix_ = 0;
    unknown_at_fix_ = c.unknown_anchor;
    before_at_fix_ = c.before_anchors;
  }
  unknown_anchor_ = c.unknown_anchor - unknown_at_fix_;
  before_anchors_ = c.before_anchors - before_at_fix_;
}

std::optional<std::string> FusionLiveness::stall_reason(Clock::time_point now, double stall_after_s) const {
  if (!stall_since_ || !last_range_) return std::nullopt;
  const double arriving_for = std::chrono::duration<double>(*last_range_ - *stall_since_).count();
  const double since_last = std::chrono::duration<double>(now - *last_range_).count();
  if (arriving_for < stall_after_s || since_last > kArrivingWithinS) return std::nullopt;
  std::string why = "no trustworthy fix for " + std::to_string(static_cast<long long>(std::floor(arriving_for))) +
                    " s while ranges arrive (" + std::to_string(reports_since_fix_) +
                    " range reports and " + std::to_string(untrusted_since_ok_) +
                    " fixes of quality degraded or reinit since the last ok fix): ";
  if (before_anchors_ > 0 && unknown_anchor_ == 0)
    why += "no anchor positions are known yet: give them (GET/PUT /api/v1/anchors, the configuration's anchors)";
  else if (unknown_anchor_ > 0)
    why += std::to_string(unknown_anchor_) +
           " ranges named anchors with no known position: make the anchor ids of GET /api/v1/anchors the ones the "
           "devices report (TREK1000 anchor k is Ak)";
  else
    why += "the anchors do not fix a position: check GET /api/v1/anchors (at least three, not on one line, where "
           "they really are)";
  return why;
}

}  // namespace uwbfuse::pipeline
