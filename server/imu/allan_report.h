#pragma once
// The Allan analysis of `uwbfuse allan` from a parsed rate table to its two outputs (the curve as
// CSV, the uwbfuse-allan/1 JSON of docs/allan.md). The CLI writes them to files; the server's job
// answers them in GET /api/v1/imu/jobs/{id}. One code path, so both give the same numbers.
#include <functional>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "fusion/allan/allan_deviation.h"
#include "fusion/allan/noise_fit.h"
#include "fusion/allan/noise_model.h"
#include "server/imu/rate_table.h"

namespace uwbfuse::imu {

// The `all` grid costs N^2/4 second differences, so it is refused above this many samples.
inline constexpr std::size_t kMaxSamplesAllGrid = 200'000;

struct AllanSettings {
  std::optional<double> rate_hz;  // Hz; unset: the file has a time column and the rate is its median step
  fusion::allan::TauGrid grid = fusion::allan::TauGrid::Octave;
  bool deg = false;    // gyro input in deg/s (else rad/s)
  bool gyro = true;    // else accelerometer, m/s^2
  std::string input_name;  // "input.file" of the JSON
  std::string csv_name;    // "curve.csv" of the JSON (the CLI's --out-csv; empty: null)
  std::string rate_label = "--rate";  // "input.rate_from" when rate_hz is set: where it came from
};

struct AllanOutput {
  nlohmann::json doc;  // uwbfuse-allan/1
  std::string csv;     // tau,adev_1[,adev_2,adev_3]
  std::size_t samples = 0, axes = 0;
  double rate_hz = 0;
  fusion::allan::AxisTerms si_terms;  // per axis, SI; NaN where not fitted
};

// Throws std::runtime_error naming what is wrong (too few samples, `all` grid on too many) and
// whatever `progress` throws. `progress` gets the share of the curves done (0..1); `warn` the
// sentence of rate_from_time. The table's rates are released axis by axis as their curve is done.
AllanOutput analyse_allan(RateTable&& table, const AllanSettings& settings,
                          const std::function<void(double)>& progress = {},
                          const std::function<void(const std::string&)>& warn = {});

}  // namespace uwbfuse::imu
