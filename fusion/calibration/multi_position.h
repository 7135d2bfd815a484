#pragma once
// The whole multi-position calibration of Tedaldi, Pretto, Menegatti (ICRA 2014) as imu_tk runs it
// (MultiPosCalibration::calibrateAccGyro), with the initial guesses derived from the data:
//  1. The first `init_static_s` seconds are static; their per-axis accelerometer variance sets
//     the scale of the detector threshold: threshold = k * |var_init| for k = k_min..k_max.
//  2. For each k: detect static intervals (static_detector.h), keep those of at least
//     `min_interval_samples` samples (need >= min_intervals of them), fit the accelerometer
//     (acc_fit.h) from an ellipsoid-fit starting point, on the first `min_interval_samples`
//     samples of every interval (imu_tk's default) or on the interval means.
//  3. Keep the k whose fit has the smallest RMS residual (imu_tk compares the summed cost, which
//     favours the k with the fewest intervals; both are reported per candidate).
//  4. Gyroscope (gyro_fit.h): bias = mean rate over the initial static interval; T, K by LM from
//     T = I, K = s0 I with s0 from the isotropic scan.
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "fusion/calibration/acc_fit.h"
#include "fusion/calibration/gyro_fit.h"
#include "fusion/calibration/static_detector.h"

namespace uwbfuse::fusion::calibration {

struct CalibrationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class KSelection { MinRms, MinTotalCost /* imu_tk */ };

struct MultiPositionConfig {
  double g = 9.81;                 // m/s^2, local gravity magnitude
  double init_static_s = 50.0;     // s, length of the initial static interval
  int window = kDefaultStaticWindow;  // samples, detector window (odd)
  int min_interval_samples = 100;  // samples: shorter static intervals are not used (imu_tk: 100)
  int min_intervals = 12;          // fewer usable intervals: that k is skipped (imu_tk: 12)
  int k_min = 2;                   // threshold multipliers tried (imu_tk: 2..10)
  int k_max = 10;
  bool acc_use_means = false;      // fit one residual per interval mean instead of per sample
  KSelection selection = KSelection::MinRms;
  LmConfig lm;
};

struct KCandidate {
  int k = 0;
  double threshold = 0.0;      // raw units squared (norm of the window's per-axis variance)
  int intervals_detected = 0;
  int intervals_used = 0;      // at least min_interval_samples long
  bool fitted = false;         // false: too few intervals
  bool ellipsoid_start = false;  // initial guess from the ellipsoid fit (else bounding box)
  double initial_cost = 0.0;   // (m/s^2)^2, 0.5 * sum r^2 at the starting point
  double cost = 0.0;           // (m/s^2)^2, 0.5 * sum r^2 after LM
  double rms = 0.0;            // m/s^2
  int iterations = 0;
  bool converged = false;
};

struct MultiPositionResult {
  ImuCalibration calib;
  int init_samples_acc = 0;
  int init_samples_gyro = 0;
  Vec3 init_acc_variance = Vec3::Zero();  // raw units squared, per axis
  int chosen_k = 0;
  double threshold = 0.0;                 // raw units squared
  std::vector<StaticInterval> intervals;  // the usable intervals of the chosen k
  std::vector<KCandidate> candidates;
  TriadCalibration acc_initial;
  bool acc_initial_from_ellipsoid = false;
  AccFit acc;
  TriadCalibration gyro_initial;
  GyroFit gyro;
};

using ProgressFn = std::function<void(const std::string&)>;
// The stage running and the share of the whole calibration done before it (0..1): one step per
// threshold multiplier k, then the gyroscope fit. It may throw to abandon the calibration.
using StageFn = std::function<void(const std::string& stage, double fraction)>;

// acc and gyro: raw series with increasing times (s). Throws CalibrationError with a message that
// says what is missing (too short, no usable static intervals, ...).
MultiPositionResult calibrate_multi_position(const TriadSeries& acc, const TriadSeries& gyro,
                                             const MultiPositionConfig& config = {},
                                             const ProgressFn& progress = {}, const StageFn& stage = {});

// The gyro motions between consecutive static intervals (acc times mapped to gyro indices) with
// the calibrated gravity directions; intervals whose gap holds fewer than 2 gyro samples are
// skipped.
std::vector<GyroMotion> gyro_motions(const TriadSeries& acc, const TriadSeries& gyro,
                                     const std::vector<StaticInterval>& intervals, const TriadCalibration& acc_calib);

}  // namespace uwbfuse::fusion::calibration
