#pragma once
// The robust statistics the survey and the delay calibration share: a pair's samples reduced to
// their median and the median's sigma (from the MAD), and the Cauchy weight of a residual.
#include <string>
#include <vector>

#include "fusion/survey/anchor_survey.h"

namespace uwbfuse::fusion::survey {

// The sigma of a sample median is sqrt(pi / 2) = 1.2533 times the mean's (asymptotically, for
// Gaussian samples); 1.4826 MAD is a normal sample's sigma.
inline constexpr double kMedianEfficiency = 1.2533141373155003;
inline constexpr double kMadToSigma = 1.482602218505602;

// The median of b[0..n), reordering it in place (no allocation: the live monitor's windows). n > 0.
double median_in_place(double* b, int n);
double sample_median(std::vector<double> v);  // v not empty

// "A0-A1": a pair as the survey's messages and tables name it.
inline std::string pair_name(const std::vector<std::string>& ids, int i, int j) { return ids[i] + "-" + ids[j]; }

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
