#pragma once
// A 6-axis MEMS IMU riding on a Motion: ideal readings from the truth kinematics (specific force
// f_b = R^T (a + (0, 0, g)), gyro = body angular rate), then motor vibration, triad scale and
// misalignment, turn-on bias plus random walk, white noise, quantization and saturation; stamps
// offset from the motion's clock, and samples dropped by a lossy link. Parameters, units and
// defaults: docs/simulator.md, "Site scenarios".
#include <cstdint>
#include <optional>

#include "fusion/sim/motion.h"
#include "fusion/sim/random.h"

namespace uwbfuse::fusion::sim {

struct ImuModelConfig {
  double rate_hz = 100.0;        // base sample rate, Hz
  // s: a sample of the motion at true time t carries the stamp t + time_offset_s (positive: the
  // stamps are late, as when the host stamps samples on arrival after a buffering delay).
  double time_offset_s = 0.0;
  // Lossy link: sample k is dropped with probability p(t) = drop_probability_max * (1 - cos(2 pi
  // t / drop_period_s)) / 2, never two in a row, so the interval is 1 or 2 base periods and the
  // local rate swings between rate_hz and (at p = 1) rate_hz / 2.
  double drop_probability_max = 0.0;
  double drop_period_s = 20.0;   // s

  Vec3 gyro_noise_density = Vec3::Constant(1.4e-4);   // rad/s/sqrt(Hz) (0.008 deg/s/sqrt(Hz))
  Vec3 accel_noise_density = Vec3::Constant(1.5e-3);  // m/s^2/sqrt(Hz) (150 ug/sqrt(Hz))
  double gyro_bias_sigma = 4.4e-3;    // rad/s, turn-on bias per axis (0.25 deg/s)
  double accel_bias_sigma = 0.05;     // m/s^2, turn-on bias per axis
  double gyro_bias_walk = 1.0e-5;     // rad/s^2/sqrt(Hz), bias random walk
  double accel_bias_walk = 1.0e-4;    // m/s^3/sqrt(Hz)
  double scale_sigma = 0.003;         // relative scale error per axis, gyro and accel
  double misalignment_sigma_deg = 0.1;  // deg, off-diagonal triad non-orthogonality
  // Output counts: +-8 g and +-1000 deg/s in int16 (0 = no quantization); readings saturate at
  // the full scale.
  double accel_lsb = 8.0 * 9.80665 / 32768.0;            // m/s^2
  double gyro_lsb = 1000.0 / 32768.0 * 0.017453292519943295;  // rad/s
  double accel_full_scale = 8.0 * 9.80665;              // m/s^2
  double gyro_full_scale = 1000.0 * 0.017453292519943295;   // rad/s

  // Motor vibration (multirotors: Motion::rotor_speed() > 0): four motors at
  // vibration_hover_hz * rotor_speed * (1 + d_i), d_i ~ U(-spread, +spread), each shaking every
  // axis with its own weight and phase; sampled without an anti-alias filter, so it aliases. RMS
  // at hover on body z (x and y: vibration_xy_ratio of it), growing with rotor speed squared.
  double vibration_accel_rms = 0.0;   // m/s^2
  double vibration_gyro_rms = 0.0;    // rad/s
  double vibration_xy_ratio = 0.6;
  double vibration_hover_hz = 110.0;  // Hz
  double vibration_motor_spread = 0.04;
};

// No noise, bias, triad error, quantization, saturation or vibration: the readings are the truth
// kinematics exactly. Keeps the rate, the time offset and the drops (timing, not noise).
void make_ideal(ImuModelConfig& c);

class ImuModel {
 public:
  // t_end: s, last stamp; time_resolution: s, stamps are rounded to it (0: not rounded).
  ImuModel(const ImuModelConfig& config, const Motion& motion, double gravity, double t_end,
           double time_resolution, std::uint64_t seed);

  bool done() const { return !ready_; }
  double next_t() const { return ready_->imu.t; }
  struct Sample {
    ImuSample imu;        // stamped
    double true_t = 0.0;  // s, the motion's time
  };
  Sample take();

  Vec3 gyro_bias() const { return bg_; }   // current, rad/s
  Vec3 accel_bias() const { return ba_; }  // current, m/s^2

 private:
  void advance();

  ImuModelConfig cfg_;
  const Motion& motion_;
  double g_, t_end_, res_;
  Rng rng_;
  Mat3 Tg_, Ta_;
  Vec3 bg_, ba_;
  double phase_[4] = {}, spread_[4] = {};
  double weight_a_[4][3] = {}, weight_g_[4][3] = {}, phase0_a_[4][3] = {}, phase0_g_[4][3] = {};
  Vec3 norm_a_, norm_g_;
  std::uint64_t k_ = 0;
  bool dropped_last_ = false;
  std::optional<Sample> ready_;
};

}  // namespace uwbfuse::fusion::sim
