#include "fusion/survey/pair_statistics.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace uwbfuse::fusion::survey {
double median_in_place(double* b, int n) {
  std::nth_element(b, b + n / 2, b + n);
  const double hi = b[n / 2];
  if (n % 2) return hi;
  return 0.5 * (*std::max_element(b, b + n / 2) + hi);
}

double sample_median(std::vector<double> v) { return median_in_place(v.data(), static_cast<int>(v.size())); }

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
