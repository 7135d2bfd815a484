#pragma once
// Allan deviation of rate samples taken at a fixed rate (IEEE Std 952-1997, annex C; NIST SP 1065).
// Computed from the running sum of the rate (the angle, in units of rate x samples), so a cluster
// average is a difference of two sums and the overlapping estimate costs O(N) per cluster size.
#include <cstddef>
#include <functional>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

namespace uwbfuse::fusion::allan {

enum class Overlap { Overlapping, Plain };

// Which cluster sizes m (tau = m / rate) to evaluate.
//  Octave: m = 1, 2, 4, 8, ...                        ~log2(N) points, cost O(N log N)
//  Decade: 10 log-spaced points per decade, m = round(10^(k/10)), duplicates dropped
//          (1, 2, 3, 4, 5, 6, 8, 10, 13, 16, 20, 25, 32, 40, 50, 63, 79, 100, ...)
//                                                      ~10 log10(N) points, cost O(N log N)
//  All:    every m from 1 to the maximum               N/2 points, cost O(N^2 / 4): only for
//                                                      short series (10^5 samples ~ 2.5e9 steps)
enum class TauGrid { Octave, Decade, All };

std::optional<TauGrid> parse_tau_grid(std::string_view name);  // "octave" | "decade" | "all"
const char* to_string(TauGrid grid);

// The largest usable cluster size: floor((N - 1) / 2) for overlapping (at least two second
// differences), floor(N / 2) for plain (at least two clusters). 0 when N is too short.
std::size_t max_cluster_size(std::size_t n_samples, Overlap overlap);

// Ascending cluster sizes of the grid, each within max_cluster_size.
std::vector<std::size_t> cluster_sizes(std::size_t n_samples, TauGrid grid, Overlap overlap);

struct AllanPoint {
  std::size_t m = 0;         // cluster size, samples
  double tau = 0.0;          // s, = m / sample_rate_hz
  double adev = 0.0;         // input units (e.g. rad/s)
  std::size_t terms = 0;     // second differences averaged
  std::size_t clusters = 0;  // independent (non-overlapping) clusters, floor(N / m): sets the noise
};

struct AllanCurve {
  std::size_t n_samples = 0;
  double sample_rate_hz = 0.0;
  Overlap overlap = Overlap::Overlapping;
  std::vector<AllanPoint> points;  // ascending tau
};

// Allan deviation of `rate` at each cluster size in `ms` (sizes beyond max_cluster_size are
// skipped). The mean is removed before summing (ADEV does not depend on it) and the sum is
// compensated, so raw counts with a large offset lose no precision. Allocates N + 1 doubles.
// Throws std::invalid_argument for a non-positive or non-finite rate or non-finite samples.
// `progress`, when set, is called after each cluster size with the share of sizes done (0..1]:
// each costs about N steps, so the share is the share of the work. It may throw to abandon the
// computation (a server cancelling a job); the exception passes through unchanged.
using AllanProgress = std::function<void(double fraction)>;
AllanCurve allan_deviation(std::span<const double> rate, double sample_rate_hz,
                           std::span<const std::size_t> ms, Overlap overlap,
                           const AllanProgress& progress = {});

// The same on a whole grid.
AllanCurve allan_deviation(std::span<const double> rate, double sample_rate_hz, TauGrid grid,
                           Overlap overlap = Overlap::Overlapping);

}  // namespace uwbfuse::fusion::allan
