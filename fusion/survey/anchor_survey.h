#pragma once
// Anchor self-survey: the anchors' layout from their own anchor-to-anchor ranges (docs/
// commissioning.md). Per pair, robust statistics of its samples (median, MAD); then a robust
// nonlinear least squares over all pairs (Cauchy loss on the pair residuals, iteratively
// reweighted Gauss-Newton) for the free coordinates and a common range bias, started from a
// closed-form layout (classical MDS of the pair medians, with sequential trilateration for
// pairs that were never measured) so no initial guess is needed.
// Frame, as is usual for self-survey: the first anchor at x = y = 0, the second on the +x axis,
// the third at y > 0. Heights: given per anchor (fixed), or estimated where the layout makes
// them observable. A layout the pairs do not determine (fewer than three anchors, all on a line,
// a disconnected graph, an anchor with too few pairs) gets a verdict, not a guess.
#include <optional>
#include <string>
#include <vector>

#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::survey {

struct PairSamples {
  int i = 0, j = 0;        // anchor indices, i != j (either order; repeated pairs are merged)
  std::vector<double> d;   // m, the measured distances
};

struct SurveyInput {
  std::vector<std::string> ids;                 // the anchors, in order of first appearance
  std::vector<std::optional<double>> height;    // m, a known z per anchor (same size as ids)
  std::vector<PairSamples> pairs;
};

struct SurveyOptions {
  double sigma_floor_m = 0.01;     // m: a pair's median is never trusted below this (multipath)
  double cauchy_scale = 2.5;       // the Cauchy loss's scale, in pair sigmas
  bool estimate_bias = true;       // a common range bias (the anchors' shared antenna-delay error)
  int min_samples = 3;             // per pair; fewer and the pair is not used
  int max_iterations = 100;
  double collinear_ratio = 0.05;   // the layout's second extent over its first below this: a line
};

struct PairResult {
  int i = 0, j = 0;
  int count = 0;            // samples
  double median_m = 0.0;    // m, of the samples
  double sigma_m = 0.0;     // m, 1-sigma of the median (MAD / sqrt(n), with the floor)
  double fitted_m = 0.0;    // m, |a_i - a_j| + bias of the solution
  double residual_m = 0.0;  // m, median - fitted
  double weight = 0.0;      // the Cauchy weight at the solution (1: inlier, -> 0: rejected)
  bool used = false;        // enough samples to enter the fit
};

struct SurveyResult {
  bool ok = false;
  std::string verdict;                // when !ok: why the layout is not determined, and what to do
  std::vector<std::string> warnings;  // e.g. pairs never measured, pairs down-weighted as NLOS
  std::vector<Vec3> position;         // m, per anchor, in the frame above
  std::vector<Vec3> sigma;            // m, 1-sigma per coordinate (0 where fixed by the frame or given)
  std::vector<bool> z_estimated;      // per anchor: z came from the ranges (not given)
  double bias_m = 0.0, bias_sigma_m = 0.0;
  bool bias_estimated = false;        // false: fixed at 0 (no redundancy to separate it)
  std::vector<PairResult> pairs;
  double rms_residual_m = 0.0;        // m, over the used pairs
  int iterations = 0;
};

SurveyResult survey_anchors(const SurveyInput& in, const SurveyOptions& opt = {});

}  // namespace uwbfuse::fusion::survey
