#pragma once
// The reference experiment of Long & Wu as a simulation with known truth: three anchors in a
// 1.2 m square at 0.3 m, a vehicle driving the nine-point zigzag and standing 15 s at each point,
// UWB ranging at 10 Hz and a 6-axis IMU at 100 Hz with the error model documented in
// docs/simulator.md. Deterministic for a seed. Pure: no I/O, no clocks.
#include <cstdint>
#include <limits>
#include <memory>
#include <span>

#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::sim {

struct PaperScenarioConfig {
  std::uint64_t seed = 1;
  double uwb_rate_hz = 10.0;
  double imu_rate_hz = 100.0;
  double truth_rate_hz = 50.0;
  // Round every value to what the real devices can represent (TREK1000: 1 mm ranges;
  // SC-AHRS-100D2: accel 1/16384 g, gyro 1/32.8 deg/s; both: 1 ms timestamps), so that encoding
  // to device bytes and parsing back is lossless.
  bool device_quantization = true;
  // Noise-model parameters live here too (with defaults calibrated to the paper; see
  // docs/simulator.md).

  // UWB ranging (per range, metres): d = |p - a_k| + c + b_k + n (+ NLOS), see docs/simulator.md.
  // c: the tag's common range offset, from its uncalibrated antenna delay: the kit's default
  // delay (16436 ticks) misses the true one by tag_antenna_delay_error_ticks, plus a per-seed
  // spread of N(0, tag_antenna_delay_spread_ticks); 1 tick = 4.69 mm of range. Every range of the
  // tag carries the same c, so a filter can estimate it (one redundant range per epoch).
  double tag_antenna_delay_error_ticks = 26.0;
  double tag_antenna_delay_spread_ticks = 1.0;
  // b_k: residual offset per anchor after the anchors' own calibration, N(0, sigma) per seed.
  // Not observable with three anchors; it sets the floor of the fused error.
  double range_bias_sigma = 0.007;
  // n: white Gaussian noise of one static DW1000 range.
  double range_sigma = 0.025;
  // NLOS: with probability nlos_probability a range gets an extra positive delay, exponential
  // with mean nlos_mean. dropout: probability that an anchor's range is missing from an epoch.
  double nlos_probability = 0.0005;
  double nlos_mean = 0.05;
  double dropout_probability = 0.01;
  double uwb_offset_s = 0.005;  // UWB epochs are not aligned with IMU samples

  // IMU (residual errors after the multi-position calibration, plus the noise of the paper's
  // Allan figures). White-noise and random-walk densities are those of state::paper_imu_noise().
  double gyro_bias_sigma = 0.3;        // deg/s, turn-on bias per axis
  double accel_bias_sigma = 0.03;      // m/s^2, turn-on bias per axis
  double gyro_scale_sigma = 0.002;     // relative scale error per axis
  double accel_scale_sigma = 0.002;
  double axis_misalignment_sigma = 0.05;  // deg, non-orthogonality of the sensor triads
  // Mounting of the IMU on the vehicle (roll, pitch, yaw in deg): body x is forward but not
  // exactly. Fixed, not seed-dependent.
  double mount_roll_deg = 0.8, mount_pitch_deg = -0.5, mount_yaw_deg = 1.5;
  // m: the tag's UWB antenna in the IMU's body frame (the paper's: none). The vehicle's path is
  // the IMU's; ranges and the truth are of the antenna, which a turn in place swings around.
  Vec3 lever_arm = Vec3::Zero();
  // Vehicle heading at the first point, deg; NaN draws it from the seed (uniform).
  double initial_yaw_deg = std::numeric_limits<double>::quiet_NaN();
  double gravity = 9.80665;  // m/s^2
};

struct SimEvent {
  enum class Kind { Ranges, Imu, Truth } kind = Kind::Truth;
  double t = 0.0;         // seconds since the start of the run
  RangeEpoch ranges;      // Kind::Ranges (anchor index k = anchor "Ak")
  ImuSample imu;          // Kind::Imu
  Vec3 truth = Vec3::Zero();  // Kind::Truth: true tag (antenna) position, metres
};

class PaperScenario {
 public:
  explicit PaperScenario(const PaperScenarioConfig& config = {});
  ~PaperScenario();
  PaperScenario(PaperScenario&&) noexcept;
  PaperScenario& operator=(PaperScenario&&) noexcept;

  std::span<const Vec3> anchors() const;           // A0 (0,0,0.3), A1 (1.2,0,0.3), A2 (0,1.2,0.3)
  std::span<const Vec3> reference_points() const;  // the nine stops in path order, z = 0.3
  // Truth of the range model, m: the tag's common offset c and the per-anchor offsets b_k.
  double common_range_offset() const;
  std::span<const double> anchor_range_offsets() const;
  double duration() const;                         // seconds

  // The next event in time order (ties: Truth, then Imu, then Ranges); false after the last.
  bool next(SimEvent& out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace uwbfuse::fusion::sim
