#pragma once
// How much one range is trusted (docs/fusion.md, "Robust ranges"). Two independent parts, each an
// inflation of the range's standard deviation (>= 1):
// - the device's own first-path diagnostic: the DW1000 reports the total received power (rssi)
//   and the first path's (fp_rssi); when the direct path is blocked the first path is weak and
//   their gap grows (Decawave APS006: under ~6 dB line of sight, over ~10 dB likely NLOS);
// - the range's residual against the filter's prediction, normalised by its own predicted
//   spread: a Huber M-estimator (full weight up to huber_k standard deviations, then the weight
//   falls as k / |nu|, which bounds the pull of any one range), and beyond reject_nu the range is
//   not used at all (an NLOS delay of several decimetres).
#include <algorithm>
#include <cmath>

namespace uwbfuse::fusion::update {

struct RobustConfig {
  double huber_k = 2.0;       // normalised residuals (standard deviations) given full weight
  double reject_nu = 4.5;     // |nu| beyond this: the range is gated out (counted)
  // First-path diagnostic: sigma x (1 + (gap - los_gap_db) / db_per_sigma) above los_gap_db.
  bool use_first_path = true;
  double los_gap_db = 6.0;      // dB
  double db_per_sigma = 4.0;    // dB of gap per extra range sigma
  double max_first_path_inflation = 5.0;
};

// >= 1; 1 when the device reports no diagnostic.
inline double first_path_inflation(double rssi, double fp_rssi, const RobustConfig& c) {
  if (!c.use_first_path || !std::isfinite(rssi) || !std::isfinite(fp_rssi)) return 1.0;
  const double gap = rssi - fp_rssi;  // dB
  return std::clamp(1.0 + (gap - c.los_gap_db) / c.db_per_sigma, 1.0, c.max_first_path_inflation);
}

// Variance inflation of the Huber weight for a squared normalised residual nis (>= 1).
inline double huber_variance_inflation(double nis, const RobustConfig& c) {
  const double nu = std::sqrt(std::max(nis, 0.0));
  return nu <= c.huber_k ? 1.0 : nu / c.huber_k;
}

}  // namespace uwbfuse::fusion::update
