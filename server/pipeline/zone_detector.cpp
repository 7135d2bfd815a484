#include "server/pipeline/zone_detector.h"

namespace uwbfuse::pipeline {

ZoneDetector::ZoneDetector(zones::ZoneSet initial, Sink sink) : sink_(std::move(sink)) {
  tracker_.set_zones(std::move(initial), 0, decided_);  // no tags yet: nothing to exit
  decided_.clear();
}

void ZoneDetector::on_fix(const server::FixRecord& fix) {
  if (fix.source != fusion::FixSource::Fused) return;
  std::lock_guard lock(mu_);
  if (fix.quality != fusion::FixQuality::Ok) {
    ++counters_.untrusted_fixes;
    return;
  }
  tracker_.on_fix(fix.run_id, fix.tag, fix.p.x(), fix.p.y(), fix.p.z(), fix.t, fix.ts_ms, decided_);
  counters_.untracked_fixes = tracker_.untracked_fixes();
  if (!decided_.empty()) emit_locked();
}

void ZoneDetector::replace(zones::ZoneSet set, std::int64_t ts_ms) {
  std::lock_guard lock(mu_);
  tracker_.set_zones(std::move(set), ts_ms, decided_);
  emit_locked();
}

void ZoneDetector::emit_locked() {
  for (const auto& e : decided_) {
    ++(e.enter ? counters_.enters : counters_.exits);
    if (sink_) sink_(e);
  }
  decided_.clear();
}

std::map<std::string, std::vector<std::string>> ZoneDetector::occupants() const {
  std::lock_guard lock(mu_);
  std::map<std::string, std::vector<std::string>> out;
  const auto inside = tracker_.occupants();
  for (std::size_t i = 0; i < inside.size(); ++i) out[tracker_.zones().zones[i].id] = inside[i];
  return out;
}

ZoneDetectorCounters ZoneDetector::counters() const {
  std::lock_guard lock(mu_);
  return counters_;
}

}  // namespace uwbfuse::pipeline
