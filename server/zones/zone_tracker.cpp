#include "server/zones/zone_tracker.h"

#include <algorithm>

namespace uwbfuse::zones {

void ZoneTracker::set_zones(ZoneSet set, std::int64_t ts_ms, std::vector<ZoneEvent>& out) {
  for (auto& [tag, state] : tags_) {
    std::vector<Side> sides(set.zones.size());
    for (std::size_t old = 0; old < set_.zones.size(); ++old) {
      const Zone& was = set_.zones[old];
      const auto kept = std::find_if(set.zones.begin(), set.zones.end(),
                                     [&](const Zone& z) { return z.id == was.id && z.same_space(was); });
      if (kept != set.zones.end()) {
        sides[static_cast<std::size_t>(kept - set.zones.begin())] = state.sides[old];
      } else if (state.sides[old].inside) {
        out.push_back({state.run, tag, was.id, false, state.last_t, ts_ms});
      }
    }
    state.sides = std::move(sides);
  }
  set_ = std::move(set);
  bounds_.clear();
  for (const Zone& z : set_.zones) bounds_.push_back(bounds_of(z.polygon));
}

void ZoneTracker::on_fix(std::int64_t run, const std::string& tag, double x, double y, double z, double t,
                         std::int64_t ts, std::vector<ZoneEvent>& out) {
  auto it = tags_.find(tag);
  if (it == tags_.end()) {
    if (tags_.size() >= max_tags_) {
      ++untracked_fixes_;
      return;
    }
    it = tags_.emplace(tag, TagState{run, t, std::vector<Side>(set_.zones.size())}).first;
  }
  TagState& st = it->second;
  st.run = run;
  st.last_t = t;
  for (std::size_t i = 0; i < set_.zones.size(); ++i) {
    Side& side = st.sides[i];
    const bool in = bounds_[i].contains({x, y}) && contains(set_.zones[i], x, y, z);
    if (in == side.inside) {
      side.pending = false;
      continue;
    }
    // A clock that went back (a new run's clock) restarts the wait instead of completing it.
    if (!side.pending || t < side.pending_since) {
      side.pending = true;
      side.pending_since = t;
    }
    if (t - side.pending_since >= set_.dwell_s) {
      side.inside = in;
      side.pending = false;
      out.push_back({run, tag, set_.zones[i].id, in, t, ts});
    }
  }
}

std::vector<std::vector<std::string>> ZoneTracker::occupants() const {
  std::vector<std::vector<std::string>> out(set_.zones.size());
  for (const auto& [tag, st] : tags_)
    for (std::size_t i = 0; i < st.sides.size(); ++i)
      if (st.sides[i].inside) out[i].push_back(tag);
  for (auto& tags : out) std::sort(tags.begin(), tags.end());
  return out;
}

}  // namespace uwbfuse::zones
