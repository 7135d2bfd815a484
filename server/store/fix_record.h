#pragma once
// A fix as the server stores and streams it.
#include <cstdint>
#include <limits>
#include <string>

#include "fusion/types/measurements.h"

namespace uwbfuse::server {

struct FixRecord {
  std::int64_t run_id = 0;
  std::string tag;                       // "T0"
  fusion::FixSource source = fusion::FixSource::Uwb;
  double t = 0.0;                        // seconds on the run's clock (simulated time for --sim)
  std::int64_t ts_ms = 0;                // server wall clock when the fix was made, Unix epoch ms
  fusion::Vec3 p = fusion::Vec3::Zero(); // metres
  double sxx = 0, syy = 0, szz = 0, sxy = 0;  // position covariance terms, m^2
  fusion::Vec3 v = fusion::Vec3::Zero(); // m/s (fused only)
  std::int64_t ref_point = -1;           // reference_points.id the tag stood on, -1 if none
  double err = std::numeric_limits<double>::quiet_NaN();  // horizontal error to the truth, m
  fusion::FixQuality quality = fusion::FixQuality::Ok;    // the estimator's trust in the fix
  // Published ahead of the time-ordered fix for the same t (FixSinks::preview); never stored.
  bool provisional = false;
};

}  // namespace uwbfuse::server
