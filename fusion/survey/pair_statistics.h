#pragma once
// The robust statistics the survey and the delay calibration share: a pair's samples reduced to
// their median and the median's sigma (from the MAD), and the Cauchy weight of a residual.
#include <vector>

#include "fusion/survey/anchor_survey.h"

namespace uwbfuse::fusion::survey {

double sample_median(std::vector<double> v);  // v not empty

struct RobustLocation {
  int count = 0;
  double median = 0.0;
  double sigma = 0.0;  // of the median: 1.2533 x 1.4826 MAD / sqrt(n), at least sigma_floor
};
RobustLocation robust_location(const std::vector<double>& v, double sigma_floor);

// Every pair of `in` with samples (both orders merged, i < j, sorted), with count, median_m,
// sigma_m and used (at least opt.min_samples); the fit's fields left at zero.
std::vector<PairResult> pair_statistics(const SurveyInput& in, const SurveyOptions& opt);

// 1 / (1 + (r / scale)^2), r in sigmas.
inline double cauchy_weight(double r, double scale) { return 1.0 / (1.0 + (r * r) / (scale * scale)); }

}  // namespace uwbfuse::fusion::survey
