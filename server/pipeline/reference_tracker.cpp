#include "server/pipeline/reference_tracker.h"

namespace uwbfuse::pipeline {

ReferenceTracker::ReferenceTracker(std::vector<ReferencePointRef> points, double radius, double still)
    : points_(std::move(points)), radius_(radius), still_(still) {}

void ReferenceTracker::on_truth(const drivers::TruthPosition& truth) {
  TagTruth& s = tags_[truth.tag];
  const bool still = (truth.p - s.last).norm() < still_;  // false on the first sample (NaN)
  s.last = truth.p;
  s.at = -1;
  s.arrival_run = 0;
  if (!still) return;
  for (const auto& rp : points_)
    if ((truth.p - rp.p).head<2>().norm() < radius_) {
      s.at = rp.id;
      s.at_p = rp.p;
      return;
    }
}

void ReferenceTracker::set_points(std::vector<ReferencePointRef> points) {
  points_ = std::move(points);
  for (auto& [tag, s] : tags_) {
    (void)tag;
    bool kept = false;
    for (const auto& rp : points_) kept = kept || (rp.id == s.at && rp.p == s.at_p);
    if (!kept) s.at = -1;
  }
}

bool ReferenceTracker::arrive(const std::string& tag, std::int64_t id, std::int64_t run) {
  for (const auto& rp : points_)
    if (rp.id == id) {
      TagTruth& s = tags_[tag];
      s.at = id;
      s.at_p = rp.p;
      s.arrival_run = run;
      return true;
    }
  return false;
}

PointAssignment ReferenceTracker::assign(const std::string& tag, const fusion::Vec3& p, std::int64_t run) const {
  auto it = tags_.find(tag);
  if (it == tags_.end() || it->second.at < 0) return {};
  if (it->second.arrival_run != 0 && it->second.arrival_run != run) return {};
  return {it->second.at, (p - it->second.at_p).head<2>().norm()};
}

}  // namespace uwbfuse::pipeline
