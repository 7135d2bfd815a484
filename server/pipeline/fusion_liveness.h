#pragma once
// Whether fusion is making trustworthy fixes from the ranges it gets: the health's answer to
// "ranges arrive, so why is nothing (or nothing usable) on the plan?" (an anchor set that fixes no
// position, anchor ids the devices do not use). A fix of quality `degraded` (its covariance over
// the bound, e.g. anchors on one line) does not count as one. Updated by the thread that owns the FusionStage; read under that thread's lock.
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "server/pipeline/fusion_stage.h"

namespace uwbfuse::pipeline {

class FusionLiveness {
 public:
  using Clock = std::chrono::steady_clock;

  // The stage's counters as of `now` (any rate: a call notes what changed since the last one).
  void update(const FusionCounters& c, Clock::time_point now);

  // Non-empty while ranges have kept arriving for `stall_after_s` (wall time) without a single
  // fix of quality ok: the reason, in words, with what to check.
  std::optional<std::string> stall_reason(Clock::time_point now, double stall_after_s = kStallAfterS) const;

  // A tag's engine needs a few epochs to initialise; the reference experiment's first fix comes
  // within 1 s. Ten seconds of ranges without one is a fault, not a start.
  static constexpr double kStallAfterS = 10.0;
  // Ranges count as still arriving when the last came this recently.
  static constexpr double kArrivingWithinS = 5.0;

 private:
  std::uint64_t ranges_seen_ = 0;  // range reports that reached the stage, used or not
  std::uint64_t fixes_ok_seen_ = 0;
  std::uint64_t fixes_seen_ = 0;
  std::uint64_t untrusted_since_ok_ = 0;  // fixes made since the last ok one (degraded, reinit)
  // Since the last fix: ranges to anchors with no position, reports before any anchor was known.
  std::uint64_t unknown_anchor_ = 0, before_anchors_ = 0;
  std::uint64_t unknown_at_fix_ = 0, before_at_fix_ = 0;  // the counters when the last fix came
  std::uint64_t reports_since_fix_ = 0;
  std::optional<Clock::time_point> last_range_;
  std::optional<Clock::time_point> stall_since_;  // the first range after the last fix
};

}  // namespace uwbfuse::pipeline
