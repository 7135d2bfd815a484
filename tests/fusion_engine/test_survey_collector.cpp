// The survey's sample collector (fusion/survey/survey_collector.h): what it keeps, what it
// refuses and counts, the cap on samples and its overflow counter, and the solver input it makes.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "fusion/survey/survey_collector.h"

using namespace uwbfuse::fusion::survey;

TEST_CASE("anchors are numbered in order of first appearance; both orders of a pair merge", "[survey][collector]") {
  SurveyCollector c;
  CHECK(c.add("A2", "A0", 3.0) == CollectResult::Added);
  CHECK(c.add("A0", "A2", 3.1) == CollectResult::Added);
  CHECK(c.add("A1", "A2", 4.0) == CollectResult::Added);
  REQUIRE(c.ids() == std::vector<std::string>{"A2", "A0", "A1"});
  const auto counts = c.pair_counts();
  REQUIRE(counts.size() == 2);
  CHECK(counts[0].i == 0);
  CHECK(counts[0].j == 1);
  CHECK(counts[0].count == 2);
  CHECK(counts[1].i == 0);
  CHECK(counts[1].j == 2);
  CHECK(counts[1].count == 1);

  const SurveyInput in = c.take_input({{"A0", 2.45}});
  REQUIRE(in.ids == c.ids());
  REQUIRE(in.height.size() == 3);
  CHECK_FALSE(in.height[0].has_value());
  CHECK(in.height[1] == 2.45);
  CHECK_FALSE(in.height[2].has_value());
  REQUIRE(in.pairs.size() == 2);
  CHECK(in.pairs[0].d == std::vector<double>{3.0, 3.1});
  CHECK(in.pairs[1].d == std::vector<double>{4.0});
}

TEST_CASE("bad samples are refused and counted by reason", "[survey][collector]") {
  SurveyCollector c;
  CHECK(c.add("A0", "A0", 1.0) == CollectResult::SameAnchor);
  CHECK(c.add("A0", "A1", 0.0) == CollectResult::BadDistance);
  CHECK(c.add("A0", "A1", -2.0) == CollectResult::BadDistance);
  CHECK(c.add("A0", "A1", std::numeric_limits<double>::quiet_NaN()) == CollectResult::BadDistance);
  CHECK(c.add("A0", "A1", SurveyCollector::kMaxRangeM + 1) == CollectResult::BadDistance);
  CHECK(c.add("A0", "A1", SurveyCollector::kMaxRangeM) == CollectResult::Added);
  CHECK(c.counters().same_anchor == 1);
  CHECK(c.counters().bad_distance == 4);
  CHECK(c.counters().added == 1);
  // A refused sample names no anchor: only the accepted one's are known.
  CHECK(c.ids() == std::vector<std::string>{"A0", "A1"});
}

TEST_CASE("past the cap, samples are dropped and counted; the earliest stay", "[survey][collector]") {
  SurveyCollector c(5);
  for (int k = 0; k < 5; ++k) CHECK(c.add("A0", "A1", 1.0 + k) == CollectResult::Added);
  CHECK(c.add("A0", "A1", 9.0) == CollectResult::OverCap);
  CHECK(c.add("A1", "A2", 9.0) == CollectResult::OverCap);
  CHECK(c.add("A1", "A1", 9.0) == CollectResult::SameAnchor);  // a bad sample is still named as bad
  CHECK(c.counters().added == 5);
  CHECK(c.counters().over_cap == 2);
  CHECK_FALSE(c.has("A2"));  // an anchor seen only past the cap is not in the survey
  const SurveyInput in = c.take_input({});
  REQUIRE(in.pairs.size() == 1);
  CHECK(in.pairs[0].d == std::vector<double>{1, 2, 3, 4, 5});
}
