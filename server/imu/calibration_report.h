#pragma once
// The report of the multi-position IMU calibration (calibration.json of `uwbfuse calibrate-imu`,
// docs/imu-calibration.md), built from the fusion result. Shared by the CLI, which writes it with
// the two .calib files, and the server's calibration job, which answers it.
#include <cstddef>
#include <string>

#include <nlohmann/json.hpp>

#include "fusion/calibration/multi_position.h"

namespace uwbfuse::imu {

// The accepted settings, as the CLI's options and the API's fields give them.
inline constexpr double kMinG = 1.0, kMaxG = 30.0;                    // m/s^2
inline constexpr double kMinInitStatic = 0.5, kMaxInitStatic = 3600;  // s
inline constexpr int kMinIntervalSamples = 10, kMaxIntervalSamples = 100000;

struct CalibrationInputs {
  std::string acc_name, gyro_name;  // the files, as the report names them
  std::size_t acc_samples = 0, gyro_samples = 0;
  std::string select = "rms";       // "rms" | "cost", as given
};

nlohmann::ordered_json calibration_report(const fusion::calibration::MultiPositionResult& res,
                                          const fusion::calibration::MultiPositionConfig& cfg,
                                          const CalibrationInputs& in);

}  // namespace uwbfuse::imu
