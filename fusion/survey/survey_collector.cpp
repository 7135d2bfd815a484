#include "fusion/survey/survey_collector.h"

#include <algorithm>
#include <cmath>

namespace uwbfuse::fusion::survey {

int SurveyCollector::id_of(const std::string& id) {
  const auto [it, fresh] = index_.emplace(id, static_cast<int>(ids_.size()));
  if (fresh) ids_.push_back(id);
  return it->second;
}

CollectResult SurveyCollector::add(const std::string& from, const std::string& to, double d_m) {
  if (from == to) {
    ++counters_.same_anchor;
    return CollectResult::SameAnchor;
  }
  if (!(std::isfinite(d_m) && d_m > 0.0 && d_m <= max_range_m_)) {
    ++counters_.bad_distance;
    return CollectResult::BadDistance;
  }
  if (counters_.added >= max_samples_) {
    ++counters_.over_cap;
    return CollectResult::OverCap;
  }
  const int a = id_of(from), b = id_of(to);
  pairs_[{std::min(a, b), std::max(a, b)}].push_back(d_m);
  ++counters_.added;
  return CollectResult::Added;
}

std::vector<SurveyCollector::PairCount> SurveyCollector::pair_counts() const {
  std::vector<PairCount> out;
  out.reserve(pairs_.size());
  for (const auto& [key, d] : pairs_) out.push_back({key.first, key.second, d.size()});
  return out;
}

SurveyInput SurveyCollector::take_input(const std::map<std::string, double>& heights) {
  SurveyInput in;
  in.ids = ids_;
  for (const auto& id : ids_) {
    const auto h = heights.find(id);
    in.height.push_back(h != heights.end() ? std::optional<double>(h->second) : std::nullopt);
  }
  for (auto& [key, d] : pairs_) in.pairs.push_back({key.first, key.second, std::move(d)});
  pairs_.clear();
  return in;
}

}  // namespace uwbfuse::fusion::survey
