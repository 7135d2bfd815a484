#pragma once
// The anchor-to-anchor ranges a survey collects, per pair, before the solver sees them: shared by
// `uwbfuse survey` (a file) and the live survey job (the running sources), so both accept and
// count the same samples. Anchors are numbered in order of first appearance (the survey's frame
// puts the first at the origin and the second on +x). The total number of samples kept is
// capped: a range past the cap is dropped and counted (the earliest samples stay; a survey needs
// a few per pair, so a full collector has long had enough).
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "fusion/survey/anchor_survey.h"

namespace uwbfuse::fusion::survey {

enum class CollectResult { Added, SameAnchor, BadDistance, OverCap };

struct CollectorCounters {
  std::uint64_t added = 0;
  std::uint64_t same_anchor = 0;    // from == to
  std::uint64_t bad_distance = 0;   // not finite, <= 0 or above max_range_m
  std::uint64_t over_cap = 0;       // dropped: max_samples were already kept
};

class SurveyCollector {
 public:
  static constexpr double kMaxRangeM = 1000.0;            // m: above this, not an anchor-to-anchor range
  static constexpr std::size_t kDefaultMaxSamples = 1u << 20;  // 8 MB of samples

  explicit SurveyCollector(std::size_t max_samples = kDefaultMaxSamples, double max_range_m = kMaxRangeM)
      : max_samples_(max_samples), max_range_m_(max_range_m) {}

  CollectResult add(const std::string& from, const std::string& to, double d_m);

  const std::vector<std::string>& ids() const { return ids_; }
  bool has(const std::string& id) const { return index_.count(id) != 0; }
  const CollectorCounters& counters() const { return counters_; }
  std::size_t max_samples() const { return max_samples_; }
  double max_range_m() const { return max_range_m_; }

  struct PairCount {
    int i = 0, j = 0;  // i < j, indices into ids()
    std::uint64_t count = 0;
  };
  std::vector<PairCount> pair_counts() const;  // by (i, j)

  // The solver's input: every anchor seen, its height from `heights` where given (m), and the
  // samples (moved out: the collector is empty of samples afterwards).
  SurveyInput take_input(const std::map<std::string, double>& heights);

 private:
  int id_of(const std::string& id);

  std::size_t max_samples_;
  double max_range_m_;
  std::vector<std::string> ids_;
  std::map<std::string, int> index_;
  std::map<std::pair<int, int>, std::vector<double>> pairs_;  // (i < j) -> m
  CollectorCounters counters_;
};

}  // namespace uwbfuse::fusion::survey
