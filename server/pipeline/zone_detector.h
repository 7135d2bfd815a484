#pragma once
// Zone enter/exit events from the fused fixes (docs/api.md, "Zones"): the thread that makes
// fixes hands each one here (FixSinks::observe); REST replaces the zones and reads the occupants.
// One mutex, uncontended on the fix path except during a PUT or a GET of the zones; a fix that
// decides nothing allocates nothing. The events go to `sink` (the store and the stream) in the
// order they were decided, under the same lock.
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "server/store/fix_record.h"
#include "server/zones/zone_tracker.h"

namespace uwbfuse::pipeline {

struct ZoneDetectorCounters {
  std::uint64_t enters = 0, exits = 0;
  std::uint64_t untrusted_fixes = 0;   // fused fixes of quality degraded or reinit: no zone state change
  std::uint64_t untracked_fixes = 0;   // fixes of tags beyond zones::kMaxTrackedTags
};

class ZoneDetector {
 public:
  using Sink = std::function<void(const zones::ZoneEvent&)>;
  ZoneDetector(zones::ZoneSet initial, Sink sink);

  // Every fix; only fused fixes of quality ok move a tag between zones.
  void on_fix(const server::FixRecord& fix);
  // A new zone set (see ZoneTracker::set_zones: exits for occupants of changed or removed zones,
  // stamped ts_ms).
  void replace(zones::ZoneSet set, std::int64_t ts_ms);
  std::map<std::string, std::vector<std::string>> occupants() const;  // zone id -> tags, sorted
  ZoneDetectorCounters counters() const;

 private:
  void emit_locked();

  mutable std::mutex mu_;
  zones::ZoneTracker tracker_;
  std::vector<zones::ZoneEvent> decided_;  // reused: cleared, not freed, after each fix
  Sink sink_;
  ZoneDetectorCounters counters_;
};

}  // namespace uwbfuse::pipeline
