#pragma once
// The two files that tune the engine to one IMU, as the server reads them:
//  - a calibration: `acc.calib` and `gyro.calib` of `uwbfuse calibrate-imu` (imu_tk's text
//    layout, server/cli/calibrate_imu_text.h), applied as X' = T*K*(X - B) to every sample;
//  - a noise file: the JSON of `uwbfuse allan --out-json` (its "noise" object, format
//    "uwbfuse-imu-noise/1"), whose densities replace the EKF's process noise.
// The parsers hand the engine SI samples (m/s^2, rad/s), so a calibration must map SI to SI: one
// fitted on raw counts (bias of thousands, scale of 1e-4) is refused, and so is a noise density
// far outside what any IMU has (paper units given as SI). Errors are ConfigError naming the file
// and the field, and saying what to do.
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "fusion/allan/noise_model.h"
#include "fusion/calibration/imu_calibration.h"
#include "fusion/engine/tag_engine.h"
#include "server/pipeline/live_config.h"  // ConfigError

namespace uwbfuse::pipeline {

enum class ImuTriad { Accelerometer, Gyroscope };

// Parses a .calib text and checks it maps SI samples to SI; `origin` (the file) prefixes errors.
fusion::calibration::TriadCalibration parse_triad_calibration(const std::string& text, ImuTriad triad,
                                                              const std::string& origin);
// Refuses a calibration whose units clearly are not those of the parsers' SI samples.
void check_calibration_units(const fusion::calibration::TriadCalibration& c, ImuTriad triad,
                             const std::string& origin);
// Reads DIR/acc.calib and DIR/gyro.calib.
fusion::calibration::ImuCalibration load_calibration_dir(const std::string& dir);
fusion::calibration::ImuCalibration load_calibration_files(const std::string& acc_path, const std::string& gyro_path);

// The noise of an `allan --out-json` document (or its bare "noise" object). Absent terms are NaN.
fusion::allan::ImuNoise parse_noise_document(const nlohmann::json& doc, const std::string& origin);
fusion::allan::ImuNoise load_noise_file(const std::string& path);
// `base` with the densities of each file in turn (a gyro file and an accelerometer file, say):
// every term a file gives replaces the one before; terms no file gives keep the base's value.
fusion::TagConfig engine_config_with_noise(const std::vector<std::string>& noise_files,
                                              fusion::TagConfig base = {});

// "gyro.json,accel.json" -> the two names (`--noise`); an empty name is a ConfigError naming `option`.
std::vector<std::string> split_file_list(const std::string& text, const std::string& option);

// Plausibility limits, SI. A noise density above these is no IMU's (look for a unit slip).
inline constexpr double kMaxGyroWhite = 0.1;    // rad/s/sqrt(Hz)   (344 deg/sqrt(h))
inline constexpr double kMaxGyroBiasRw = 0.1;   // rad/s^2/sqrt(Hz)
inline constexpr double kMaxAccelWhite = 1.0;   // m/s^2/sqrt(Hz)
inline constexpr double kMaxAccelBiasRw = 1.0;  // m/s^3/sqrt(Hz)
// A calibration for SI samples: scale and misalignment diagonals near 1, bias below these.
inline constexpr double kMinScale = 0.5, kMaxScale = 2.0;
inline constexpr double kMaxAccBias = 20.0;   // m/s^2 (2 g)
inline constexpr double kMaxGyroBias = 1.0;   // rad/s (57 deg/s)

}  // namespace uwbfuse::pipeline
