#pragma once
// Decides from the IMU alone whether the target is standing still: over the last `kWindow`
// samples the specific force and the rate must both be quiet (small spread) and the rate small,
// and the mean specific force must stay where it was when the quiet began: a vehicle that starts
// off smoothly (jerk-limited, as a lift truck does) keeps a quiet window while its specific force
// tilts by its acceleration, and zero-velocity updates would fold that acceleration into the
// accelerometer bias. A constant-velocity drive is also "quiet" to an IMU, so callers combine
// this with the filter's own speed estimate before applying a zero-velocity update.
#include <array>
#include <cmath>

#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::update {

struct StaticDetectorConfig {
  double accel_std_max = 0.1;    // m/s^2, per-axis spread of the specific force (sensor noise and vibration)
  double gyro_std_max = 0.02;    // rad/s, per-axis spread of the rate
  double gyro_mean_max = 0.05;   // rad/s, |mean rate| (covers an uncalibrated gyro bias)
  double accel_drift_max = 0.05; // m/s^2, |mean specific force - its value when the quiet began|
};

class StaticDetector {
 public:
  static constexpr int kWindow = 50;  // samples (0.5 s at 100 Hz); a fixed ring, no allocation

  explicit StaticDetector(const StaticDetectorConfig& c = {}) : cfg_(c) {}

  void push(const Vec3& acc, const Vec3& gyro) {
    window_[head_].head<3>() = acc;
    window_[head_].tail<3>() = gyro;
    head_ = (head_ + 1) % kWindow;
    if (count_ < kWindow) ++count_;
    cache_.valid = false;
    const bool quiet = window_quiet();
    if (quiet && !have_reference_) {
      reference_ = summary().mean_acc;
      have_reference_ = true;
    } else if (!quiet) {
      have_reference_ = false;
    }
  }
  void clear() {
    count_ = 0;
    head_ = 0;
    cache_.valid = false;
    have_reference_ = false;
  }
  bool full() const { return count_ == kWindow; }

  // The window's statistics are computed once per pushed sample, on first use (the engine asks
  // for them several times per sample).
  Vec3 mean_acc() const { return summary().mean_acc; }
  Vec3 mean_gyro() const { return summary().mean_gyro; }
  bool accel_quiet() const {
    return window_quiet() && have_reference_ && (summary().mean_acc - reference_).norm() < cfg_.accel_drift_max;
  }
  // The largest per-axis standard deviation over the window: specific force (m/s^2), rate (rad/s).
  double acc_spread() const { return summary().max_std_acc; }
  double gyro_spread() const { return summary().max_std_gyro; }
  bool is_static() const {
    return accel_quiet() && summary().max_std_gyro < cfg_.gyro_std_max &&
           summary().mean_gyro.norm() < cfg_.gyro_mean_max;
  }

 private:
  struct Summary {
    bool valid = false;
    Vec3 mean_acc, mean_gyro;
    double max_std_acc, max_std_gyro;
  };
  // Specific force and rate side by side, [acc; gyro]: the sums over the window run on both at
  // once, two components per SIMD operation (a 3-vector does not vectorise). Each component is
  // summed in the same order as on its own, so the results are the same bits.
  using Six = Eigen::Matrix<double, 6, 1>;
  const Summary& summary() const {
    if (!cache_.valid) {
      Six sum = Six::Zero();
      for (int i = 0; i < count_; ++i) sum += window_[i];
      const Six mean = count_ > 0 ? Six(sum / count_) : sum;
      Six var = Six::Zero();
      for (int i = 0; i < count_; ++i) var += (window_[i] - mean).cwiseAbs2();
      cache_.mean_acc = mean.head<3>();
      cache_.mean_gyro = mean.tail<3>();
      cache_.max_std_acc = count_ > 0 ? std::sqrt(var.head<3>().maxCoeff() / count_) : 0.0;
      cache_.max_std_gyro = count_ > 0 ? std::sqrt(var.tail<3>().maxCoeff() / count_) : 0.0;
      cache_.valid = true;
    }
    return cache_;
  }

  bool window_quiet() const { return full() && summary().max_std_acc < cfg_.accel_std_max; }

  StaticDetectorConfig cfg_;
  std::array<Six, kWindow> window_{};
  Vec3 reference_ = Vec3::Zero();  // m/s^2, the mean specific force when the quiet began
  bool have_reference_ = false;
  int head_ = 0;
  int count_ = 0;
  mutable Summary cache_;
};

}  // namespace uwbfuse::fusion::update
