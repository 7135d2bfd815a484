#include "fusion/survey/pair_statistics.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace uwbfuse::fusion::survey {
namespace {
// The sigma of a sample median is sqrt(pi / 2) = 1.2533 times the mean's; 1.4826 MAD is a normal
// sample's sigma.
constexpr double kMedianEfficiency = 1.2533141373155;
constexpr double kMadToSigma = 1.482602218505602;
}  // namespace

double sample_median(std::vector<double> v) {
  const std::size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + h, v.end());
  const double hi = v[h];
  if (v.size() % 2 == 1) return hi;
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + h));
}

RobustLocation robust_location(const std::vector<double>& v, double sigma_floor) {
  RobustLocation out;
  out.count = static_cast<int>(v.size());
  if (v.empty()) return out;
  out.median = sample_median(v);
  std::vector<double> dev(v.size());
  for (std::size_t k = 0; k < v.size(); ++k) dev[k] = std::abs(v[k] - out.median);
  const double sd = kMadToSigma * sample_median(dev);
  out.sigma = std::max(kMedianEfficiency * sd / std::sqrt(static_cast<double>(out.count)), sigma_floor);
  return out;
}

std::vector<PairResult> pair_statistics(const SurveyInput& in, const SurveyOptions& opt) {
  const int n = static_cast<int>(in.ids.size());
  std::map<std::pair<int, int>, std::vector<double>> samples;
  for (const PairSamples& p : in.pairs) {
    if (p.i == p.j || p.i < 0 || p.j < 0 || p.i >= n || p.j >= n) continue;
    std::vector<double>& v = samples[{std::min(p.i, p.j), std::max(p.i, p.j)}];
    for (const double d : p.d)
      if (std::isfinite(d) && d > 0.0) v.push_back(d);
  }
  std::vector<PairResult> out;
  for (const auto& [key, v] : samples) {
    PairResult pr;
    pr.i = key.first;
    pr.j = key.second;
    const RobustLocation l = robust_location(v, opt.sigma_floor_m);
    pr.count = l.count;
    pr.median_m = l.median;
    pr.sigma_m = l.sigma;
    pr.used = pr.count >= opt.min_samples;
    out.push_back(pr);
  }
  return out;
}

}  // namespace uwbfuse::fusion::survey
