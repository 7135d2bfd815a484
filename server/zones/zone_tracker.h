#pragma once
// Enter/exit detection per tag x zone with a dwell time against flicker on a boundary: a tag's
// side of a zone changes only once its trusted fixes have been on the other side for dwell_s
// seconds of the run's clock (fix t). Every fix is an instant sample: a fix back on the old side
// before dwell_s cancels the change, so a flicker shorter than the dwell makes no event.
// Not thread-safe (the caller serialises); no allocation per fix once a tag is known.
#include <cstddef>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "server/zones/zone.h"

namespace uwbfuse::zones {

inline constexpr std::size_t kMaxTrackedTags = 1024;  // tags x zones state is bounded by this x kMaxZones

struct ZoneEvent {
  std::int64_t run = 0;
  std::string tag;
  std::string zone;        // zone id
  bool enter = true;       // false: exit
  double t = 0.0;          // s, run's clock of the fix that decided it
  std::int64_t ts = 0;     // epoch ms of that fix (or of the zone change that caused an exit)
};

class ZoneTracker {
 public:
  explicit ZoneTracker(std::size_t max_tags = kMaxTrackedTags) : max_tags_(max_tags) {}

  // Replaces the zones. A zone whose id, outline and height bounds are unchanged keeps its state;
  // every tag inside a zone that is removed or changed gets an exit (stamped `ts_ms`, its last
  // fix's t), appended to `out`, and that zone starts over empty.
  void set_zones(ZoneSet set, std::int64_t ts_ms, std::vector<ZoneEvent>& out);
  const ZoneSet& zones() const { return set_; }

  // One trusted fix (x, y, z in metres; t seconds on the run's clock; ts epoch ms). Events it
  // decides are appended to `out`. A tag beyond max_tags is not tracked (counted).
  void on_fix(std::int64_t run, const std::string& tag, double x, double y, double z, double t, std::int64_t ts,
              std::vector<ZoneEvent>& out);

  // The tags inside each zone now (zone order; tags sorted).
  std::vector<std::vector<std::string>> occupants() const;
  std::uint64_t untracked_fixes() const { return untracked_fixes_; }
  std::size_t tracked_tags() const { return tags_.size(); }

 private:
  struct Side {
    bool inside = false;
    bool pending = false;      // the fixes are on the other side since pending_since
    double pending_since = 0;  // s
  };
  struct TagState {
    std::int64_t run = 0;
    double last_t = 0;
    std::vector<Side> sides;   // one per zone, in set_.zones order
  };

  std::size_t max_tags_;
  ZoneSet set_;
  std::vector<Bounds> bounds_;  // per zone, in set_.zones order
  std::unordered_map<std::string, TagState> tags_;
  std::uint64_t untracked_fixes_ = 0;
};

}  // namespace uwbfuse::zones
