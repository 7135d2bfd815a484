#include "fusion/allan/allan_deviation.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace uwbfuse::fusion::allan {

std::optional<TauGrid> parse_tau_grid(std::string_view name) {
  if (name == "octave") return TauGrid::Octave;
  if (name == "decade") return TauGrid::Decade;
  if (name == "all") return TauGrid::All;
  return std::nullopt;
}

const char* to_string(TauGrid grid) {
  switch (grid) {
    case TauGrid::Octave: return "octave";
    case TauGrid::Decade: return "decade";
    case TauGrid::All: return "all";
  }
  return "?";
}

std::size_t max_cluster_size(std::size_t n, Overlap overlap) {
  if (overlap == Overlap::Overlapping) return n >= 3 ? (n - 1) / 2 : 0;
  return n / 2;
}

std::vector<std::size_t> cluster_sizes(std::size_t n, TauGrid grid, Overlap overlap) {
  const std::size_t m_max = max_cluster_size(n, overlap);
  std::vector<std::size_t> ms;
  switch (grid) {
    case TauGrid::Octave:
      for (std::size_t m = 1; m <= m_max; m *= 2) ms.push_back(m);
      break;
    case TauGrid::Decade:
      for (int k = 0;; ++k) {
        const double m = std::round(std::pow(10.0, k / 10.0));
        if (m > static_cast<double>(m_max)) break;
        const auto mi = static_cast<std::size_t>(m);
        if (ms.empty() || ms.back() != mi) ms.push_back(mi);
      }
      break;
    case TauGrid::All:
      ms.reserve(m_max);
      for (std::size_t m = 1; m <= m_max; ++m) ms.push_back(m);
      break;
  }
  return ms;
}

namespace {

// x[0] = 0, x[k+1] = sum_{i<=k} (y_i - mean): the angle in units of rate x samples.
std::vector<double> centred_running_sum(std::span<const double> y) {
  long double total = 0.0L;
  for (double v : y) {
    if (!std::isfinite(v)) throw std::invalid_argument("allan: rate samples must be finite");
    total += v;
  }
  const double mean = static_cast<double>(total / static_cast<long double>(y.size()));
  std::vector<double> x(y.size() + 1);
  double sum = 0.0, carry = 0.0;  // Neumaier compensated sum
  x[0] = 0.0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    const double v = y[i] - mean;
    const double t = sum + v;
    carry += std::abs(sum) >= std::abs(v) ? (sum - t) + v : (v - t) + sum;
    sum = t;
    x[i + 1] = sum + carry;
  }
  return x;
}

// Sum of (x[i+2m] - 2 x[i+m] + x[i])^2 over i = 0, step, 2 step, ... while i + 2m < x.size().
// Four accumulators let the compiler keep several additions in flight.
double sum_second_differences(const std::vector<double>& x, std::size_t m, std::size_t step,
                              std::size_t& terms) {
  const std::size_t last = x.size() - 1 - 2 * m;  // largest valid i
  const double* p = x.data();
  double acc[4] = {0, 0, 0, 0};
  std::size_t i = 0, count = 0;
  if (step == 1) {
    for (; i + 3 <= last; i += 4) {
      for (int k = 0; k < 4; ++k) {
        const double d = p[i + k + 2 * m] - 2.0 * p[i + k + m] + p[i + k];
        acc[k] += d * d;
      }
    }
    count = i;
  }
  for (; i <= last; i += step, ++count) {
    const double d = p[i + 2 * m] - 2.0 * p[i + m] + p[i];
    acc[0] += d * d;
  }
  terms = count;
  return (acc[0] + acc[1]) + (acc[2] + acc[3]);
}

}  // namespace

AllanCurve allan_deviation(std::span<const double> rate, double sample_rate_hz,
                           std::span<const std::size_t> ms, Overlap overlap, const AllanProgress& progress) {
  if (!(sample_rate_hz > 0.0) || !std::isfinite(sample_rate_hz))
    throw std::invalid_argument("allan: the sample rate must be a positive number of Hz");
  AllanCurve curve;
  curve.n_samples = rate.size();
  curve.sample_rate_hz = sample_rate_hz;
  curve.overlap = overlap;
  const std::size_t m_max = max_cluster_size(rate.size(), overlap);
  if (m_max == 0) return curve;
  const std::vector<double> x = centred_running_sum(rate);
  curve.points.reserve(ms.size());
  std::size_t done = 0;
  for (std::size_t m : ms) {
    ++done;
    if (progress) progress(static_cast<double>(done - 1) / static_cast<double>(ms.size()));
    if (m == 0 || m > m_max) continue;
    AllanPoint pt;
    pt.m = m;
    pt.tau = static_cast<double>(m) / sample_rate_hz;
    const double s = sum_second_differences(x, m, overlap == Overlap::Overlapping ? 1 : m, pt.terms);
    // sigma^2 = <(ybar_{k+1} - ybar_k)^2> / 2 with ybar = (x[i+m] - x[i]) / m.
    pt.adev = std::sqrt(s / (2.0 * static_cast<double>(pt.terms))) / static_cast<double>(m);
    pt.clusters = rate.size() / m;
    curve.points.push_back(pt);
  }
  if (progress) progress(1.0);
  std::sort(curve.points.begin(), curve.points.end(),
            [](const AllanPoint& a, const AllanPoint& b) { return a.m < b.m; });
  return curve;
}

AllanCurve allan_deviation(std::span<const double> rate, double sample_rate_hz, TauGrid grid,
                           Overlap overlap) {
  const auto ms = cluster_sizes(rate.size(), grid, overlap);
  return allan_deviation(rate, sample_rate_hz, ms, overlap);
}

}  // namespace uwbfuse::fusion::allan
