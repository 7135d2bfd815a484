// The anchor self-survey (fusion/survey/anchor_survey.h) against layouts with known truth:
// ranges simulated here from the true anchors (noise, NLOS excesses, a common bias, a pair
// behind a wall), the truth brought into the survey's frame independently (anchor 0 at x = y = 0,
// anchor 1 on +x, anchor 2 at y > 0), and the degenerate layouts' verdicts.
#include <catch2/catch.hpp>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "fusion/sim/random.h"
#include "fusion/survey/anchor_survey.h"

using namespace uwbfuse::fusion;
using survey::PairSamples;
using survey::SurveyInput;
using survey::SurveyResult;

namespace {

struct Ranging {
  double sigma = 0.03;        // m
  double bias = 0.05;         // m, common to every pair
  double nlos_p = 0.05;       // share of samples with an NLOS excess
  double nlos_mean = 0.4;     // m, the excess ~ Exp(mean)
  int samples = 200;          // per pair
};

SurveyInput make_input(const std::vector<Vec3>& truth, const Ranging& rg, sim::Rng& rng, bool heights = true,
                       const std::vector<std::pair<int, int>>& skip = {},
                       const std::vector<std::pair<std::pair<int, int>, double>>& walls = {}) {
  SurveyInput in;
  const int n = static_cast<int>(truth.size());
  for (int k = 0; k < n; ++k) {
    std::string id = "A";
    id += std::to_string(k);
    in.ids.push_back(id);
    in.height.push_back(heights ? std::optional<double>(truth[k].z()) : std::nullopt);
  }
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      bool skipped = false;
      for (const auto& s : skip) skipped = skipped || (s.first == i && s.second == j);
      if (skipped) continue;
      double wall = 0.0;
      for (const auto& w : walls)
        if (w.first.first == i && w.first.second == j) wall = w.second;
      PairSamples p;
      // Alternate the order as anchors report each other both ways.
      p.i = (i + j) % 2 ? i : j;
      p.j = (i + j) % 2 ? j : i;
      const double d = (truth[i] - truth[j]).norm();
      for (int s = 0; s < rg.samples; ++s) {
        double m = d + rg.bias + wall + rg.sigma * rng.normal();
        if (rng.uniform() < rg.nlos_p) m += rng.exponential(rg.nlos_mean);
        p.d.push_back(m);
      }
      in.pairs.push_back(p);
    }
  return in;
}

// The truth in the survey's frame, computed here on its own: translate anchor 0 to x = y = 0,
// rotate anchor 1 onto +x, reflect so anchor 2 has y > 0.
std::vector<Vec3> in_frame(std::vector<Vec3> a) {
  const Eigen::Vector2d o = a[0].head<2>();
  const Eigen::Vector2d e1 = (a[1].head<2>() - o).normalized();
  const Eigen::Vector2d e2(-e1.y(), e1.x());
  double flip = 1.0;
  if ((a[2].head<2>() - o).dot(e2) < 0.0) flip = -1.0;
  for (Vec3& p : a) {
    const Eigen::Vector2d q = p.head<2>() - o;
    p = Vec3(q.dot(e1), flip * q.dot(e2), p.z());
  }
  return a;
}

// A warehouse: five anchors on walls and columns at 2.2 to 4.6 m, 20 m x 12 m.
std::vector<Vec3> warehouse() {
  return {{1.0, 2.0, 4.6}, {21.0, 1.0, 3.1}, {20.0, 13.0, 4.4}, {0.5, 12.5, 2.2}, {10.0, 7.0, 3.5}};
}

double max_horizontal_error(const SurveyResult& r, const std::vector<Vec3>& truth) {
  double e = 0.0;
  for (std::size_t k = 0; k < truth.size(); ++k) e = std::max(e, (r.position[k] - truth[k]).head<2>().norm());
  return e;
}

}  // namespace

TEST_CASE("a warehouse with heights given is surveyed to centimetres, in the survey's frame", "[survey]") {
  sim::Rng rng(11);
  const std::vector<Vec3> truth = warehouse();
  const SurveyResult r = survey::survey_anchors(make_input(truth, Ranging{}, rng));
  INFO(r.verdict);
  REQUIRE(r.ok);
  const std::vector<Vec3> f = in_frame(truth);
  CHECK(r.position[0].head<2>().norm() == 0.0);
  CHECK(r.position[1].y() == 0.0);
  CHECK(r.position[1].x() > 0.0);
  CHECK(r.position[2].y() > 0.0);
  CHECK(max_horizontal_error(r, f) < 0.02);
  for (std::size_t k = 0; k < truth.size(); ++k) CHECK(r.position[k].z() == truth[k].z());  // given, kept
  // The common bias is separated from the layout (5 anchors: 10 pairs over 7 coordinates).
  REQUIRE(r.bias_estimated);
  CHECK(r.bias_m == Approx(0.05).margin(0.01));
  CHECK(r.bias_sigma_m > 0.0);
  CHECK(r.rms_residual_m < 0.02);
  CHECK(r.sigma[0].head<2>().isZero());  // fixed by the frame
  CHECK(r.sigma[1].y() == 0.0);
  CHECK(r.sigma[3].x() > 0.0);
}

TEST_CASE("a pair behind a wall is down-weighted and named, the layout unharmed", "[survey]") {
  sim::Rng rng(12);
  const std::vector<Vec3> truth = warehouse();
  // A0-A2 always 0.6 m long (through a rack): the other nine pairs outvote it.
  const SurveyResult r = survey::survey_anchors(make_input(truth, Ranging{}, rng, true, {}, {{{0, 2}, 0.6}}));
  REQUIRE(r.ok);
  CHECK(max_horizontal_error(r, in_frame(truth)) < 0.03);
  bool named = false;
  for (const survey::PairResult& p : r.pairs)
    if (p.i == 0 && p.j == 2) {
      CHECK(p.weight < 0.3);
      CHECK(p.residual_m == Approx(0.6).margin(0.05));
    }
  for (const std::string& w : r.warnings) named = named || w.find("A0-A2") != std::string::npos;
  CHECK(named);
}

TEST_CASE("the reported sigmas cover the errors (Monte-Carlo over layouts' noise)", "[survey]") {
  // 40 surveys of the warehouse with 30 samples per pair: the horizontal errors normalised by
  // their own sigmas should have an RMS near 1 (0.5..1.6 allows for the sigma floor).
  double sum = 0.0;
  int n = 0;
  Ranging rg;
  rg.samples = 30;
  rg.nlos_p = 0.0;
  for (int seed = 0; seed < 40; ++seed) {
    sim::Rng rng(100 + seed);
    const std::vector<Vec3> truth = warehouse();
    const SurveyResult r = survey::survey_anchors(make_input(truth, rg, rng));
    REQUIRE(r.ok);
    const std::vector<Vec3> f = in_frame(truth);
    for (std::size_t k = 1; k < truth.size(); ++k)
      for (int c = 0; c < 2; ++c)
        if (r.sigma[k](c) > 0.0) {
          const double z = (r.position[k](c) - f[k](c)) / r.sigma[k](c);
          sum += z * z;
          ++n;
        }
  }
  const double rms = std::sqrt(sum / n);
  INFO("RMS of error / sigma: " << rms);
  CHECK(rms > 0.5);
  CHECK(rms < 1.6);
}

TEST_CASE("a height not given is estimated where the others' heights make it observable", "[survey]") {
  sim::Rng rng(13);
  const std::vector<Vec3> truth = warehouse();
  SurveyInput in = make_input(truth, Ranging{}, rng);
  in.height[4].reset();  // the column anchor's height unknown
  const SurveyResult r = survey::survey_anchors(in);
  INFO(r.verdict);
  REQUIRE(r.ok);
  CHECK(r.z_estimated[4]);
  CHECK_FALSE(r.z_estimated[0]);
  CHECK(std::abs(r.position[4].z() - truth[4].z()) < 4.0 * r.sigma[4].z() + 0.02);
  CHECK(max_horizontal_error(r, in_frame(truth)) < 0.05);
}

TEST_CASE("three anchors: exactly determined, the bias not estimated and said so", "[survey]") {
  sim::Rng rng(14);
  const std::vector<Vec3> truth{{0.0, 0.0, 1.0}, {1.75, 0.0, 1.0}, {1.2, 1.3, 1.0}};
  Ranging rg;
  rg.bias = 0.0;
  rg.nlos_p = 0.0;
  const SurveyResult r = survey::survey_anchors(make_input(truth, rg, rng));
  REQUIRE(r.ok);
  CHECK_FALSE(r.bias_estimated);
  CHECK(r.bias_m == 0.0);
  bool said = false;
  for (const std::string& w : r.warnings) said = said || w.find("bias is not estimated") != std::string::npos;
  CHECK(said);
  CHECK(max_horizontal_error(r, in_frame(truth)) < 0.01);
}

TEST_CASE("degenerate layouts get a verdict, not a guess", "[survey]") {
  Ranging rg;
  SECTION("fewer than three anchors") {
    sim::Rng rng(15);
    const SurveyResult r = survey::survey_anchors(make_input({{0, 0, 2}, {5, 0, 2}}, rg, rng));
    CHECK_FALSE(r.ok);
    CHECK(r.verdict.find("at least three") != std::string::npos);
  }
  SECTION("all on a line") {
    sim::Rng rng(16);
    const SurveyResult r =
        survey::survey_anchors(make_input({{0, 0, 2}, {5, 0.05, 2}, {10, -0.05, 2}, {15, 0.02, 2}}, rg, rng));
    CHECK_FALSE(r.ok);
    CHECK(r.verdict.find("line") != std::string::npos);
  }
  SECTION("a disconnected pair graph") {
    sim::Rng rng(17);
    const std::vector<Vec3> a{{0, 0, 2}, {5, 0, 2}, {5, 5, 2}, {0, 5, 2}};
    const SurveyResult r = survey::survey_anchors(make_input(a, rg, rng, true, {{0, 2}, {0, 3}, {1, 2}, {1, 3}}));
    CHECK_FALSE(r.ok);
    CHECK(r.verdict.find("do not connect A2, A3") != std::string::npos);
  }
  SECTION("an anchor with two pairs only could be at either of two mirror points") {
    sim::Rng rng(18);
    const std::vector<Vec3> a{{0, 0, 2}, {5, 0, 2}, {5, 5, 2}, {0, 5, 2}, {2.5, 8, 2}};
    const SurveyResult r = survey::survey_anchors(make_input(a, rg, rng, true, {{0, 4}, {1, 4}}));
    CHECK_FALSE(r.ok);
    CHECK(r.verdict.find("anchor A4 has 2 measured pair(s)") != std::string::npos);
  }
  SECTION("heights not given on a flat layout are not observable") {
    sim::Rng rng(19);
    const std::vector<Vec3> a{{0, 0, 2.5}, {6, 0, 2.5}, {6, 5, 2.5}, {0, 5, 2.5}, {3, 2.5, 2.5}};
    const SurveyResult r = survey::survey_anchors(make_input(a, rg, rng, false));
    CHECK_FALSE(r.ok);
    CHECK(r.verdict.find("--height") != std::string::npos);
  }
  SECTION("a pair never measured is reported, and the rest still determines the layout") {
    sim::Rng rng(20);
    const std::vector<Vec3> truth = warehouse();
    const SurveyResult r = survey::survey_anchors(make_input(truth, rg, rng, true, {{0, 2}}));
    REQUIRE(r.ok);
    bool said = false;
    for (const std::string& w : r.warnings) said = said || w == "pair A0-A2: never measured";
    CHECK(said);
    CHECK(max_horizontal_error(r, in_frame(truth)) < 0.03);
  }
}
