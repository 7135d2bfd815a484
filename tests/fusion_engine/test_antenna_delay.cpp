// Antenna-delay calibration (fusion/survey/antenna_delay.h) against ranges simulated here with
// known per-device delays: anchors from their anchor-to-anchor ranges over a known layout, a tag
// from a known point; the degenerate pair graphs' verdicts; the DW1000 tick.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "fusion/sim/random.h"
#include "fusion/survey/antenna_delay.h"

using namespace uwbfuse::fusion;
using survey::SurveyInput;

namespace {

const std::vector<Vec3> kAnchors{{0.0, 0.0, 2.5}, {12.0, 0.0, 2.4}, {12.0, 8.0, 2.6}, {0.0, 8.0, 2.5}, {6.0, 4.0, 3.0}};
const std::vector<double> kDelta{0.03, -0.02, 0.05, 0.0, 0.01};  // m

SurveyInput anchor_ranges(sim::Rng& rng, const std::vector<std::pair<int, int>>& only = {}, int wall_i = -1,
                          int wall_j = -1) {
  SurveyInput in;
  const int n = static_cast<int>(kAnchors.size());
  for (int k = 0; k < n; ++k) {
    std::string id = "A";
    id += std::to_string(k);
    in.ids.push_back(id);
    in.height.push_back(std::nullopt);
  }
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      bool take = only.empty();
      for (const auto& p : only) take = take || (p.first == i && p.second == j);
      if (!take) continue;
      survey::PairSamples p{i, j, {}};
      const double d = (kAnchors[i] - kAnchors[j]).norm() + kDelta[i] + kDelta[j] + (i == wall_i && j == wall_j ? 0.5 : 0.0);
      for (int s = 0; s < 200; ++s) {
        double m = d + 0.03 * rng.normal();
        if (rng.uniform() < 0.05) m += rng.exponential(0.4);
        p.d.push_back(m);
      }
      in.pairs.push_back(p);
    }
  return in;
}

}  // namespace

TEST_CASE("one DW1000 tick is 15.65 ps, 4.69 mm of range", "[delay]") {
  CHECK(survey::kDw1000TickSeconds == Approx(15.65e-12).epsilon(1e-3));
  CHECK(survey::kDw1000TickMetres == Approx(0.0046917).epsilon(1e-4));
  CHECK(survey::delay_ticks(0.0469) == Approx(10.0).epsilon(1e-3));
}

TEST_CASE("anchor delays from anchor-to-anchor ranges over a known layout", "[delay]") {
  sim::Rng rng(31);
  const survey::AnchorDelayResult r = survey::calibrate_anchor_delays(anchor_ranges(rng), kAnchors);
  INFO(r.verdict);
  REQUIRE(r.ok);
  for (std::size_t k = 0; k < kAnchors.size(); ++k) {
    INFO("anchor " << k << ": " << r.anchor[k].delta_m << " +- " << r.anchor[k].sigma_m);
    CHECK(std::abs(r.anchor[k].delta_m - kDelta[k]) < 0.01);
    CHECK(r.anchor[k].sigma_m > 0.0);
    CHECK(std::abs(r.anchor[k].delta_m - kDelta[k]) < 4.0 * r.anchor[k].sigma_m + 0.005);
  }
  CHECK(r.rms_residual_m < 0.02);
}

TEST_CASE("a pair behind a wall does not set two anchors' delays", "[delay]") {
  sim::Rng rng(32);
  const survey::AnchorDelayResult r = survey::calibrate_anchor_delays(anchor_ranges(rng, {}, 0, 2), kAnchors);
  REQUIRE(r.ok);
  for (std::size_t k = 0; k < kAnchors.size(); ++k) CHECK(std::abs(r.anchor[k].delta_m - kDelta[k]) < 0.015);
  bool named = false;
  for (const std::string& w : r.warnings) named = named || w.find("A0-A2") != std::string::npos;
  CHECK(named);
}

TEST_CASE("pairs that do not separate the delays get a verdict", "[delay]") {
  sim::Rng rng(33);
  // Four anchors ranged around the square only: delta_i + delta_j on an even cycle leaves
  // (+x, -x, +x, -x) free.
  SurveyInput in = anchor_ranges(rng, {{0, 1}, {1, 2}, {2, 3}, {0, 3}});
  const std::vector<Vec3> four(kAnchors.begin(), kAnchors.begin() + 4);
  in.ids.resize(4);
  in.height.resize(4);
  const survey::AnchorDelayResult r = survey::calibrate_anchor_delays(in, four);
  CHECK_FALSE(r.ok);
  CHECK(r.verdict.find("even length") != std::string::npos);
  // A diagonal makes a triangle: determined.
  SurveyInput d = anchor_ranges(rng, {{0, 1}, {1, 2}, {2, 3}, {0, 3}, {0, 2}});
  d.ids.resize(4);
  d.height.resize(4);
  const survey::AnchorDelayResult ok = survey::calibrate_anchor_delays(d, four);
  REQUIRE(ok.ok);
  for (int k = 0; k < 4; ++k) CHECK(std::abs(ok.anchor[k].delta_m - kDelta[k]) < 0.015);
}

TEST_CASE("a tag's delay from a known point, one anchor in NLOS left as its residual bias", "[delay]") {
  sim::Rng rng(34);
  const Vec3 point(4.0, 3.0, 1.0);
  const double tag = 0.12;
  std::vector<std::vector<double>> ranges(kAnchors.size());
  for (std::size_t k = 0; k < kAnchors.size(); ++k) {
    const double d = (point - kAnchors[k]).norm() + tag + kDelta[k] + (k == 3 ? 0.3 : 0.0);
    for (int s = 0; s < 100; ++s) ranges[k].push_back(d + 0.05 * rng.normal());
  }
  const survey::TagDelayResult r = survey::calibrate_tag_delay(point, kAnchors, kDelta, ranges);
  REQUIRE(r.ok);
  CHECK(r.tag.delta_m == Approx(tag).margin(0.01));
  CHECK(r.tag.sigma_m > 0.0);
  CHECK(r.residual_bias_m[3] == Approx(0.3).margin(0.02));
  CHECK(std::abs(r.residual_bias_m[0]) < 0.02);
  CHECK(r.count[2] == 100);

  std::vector<std::vector<double>> one(kAnchors.size());
  one[1] = ranges[1];
  const survey::TagDelayResult v = survey::calibrate_tag_delay(point, kAnchors, kDelta, one);
  CHECK_FALSE(v.ok);
  CHECK(v.verdict.find("at least two") != std::string::npos);
}
