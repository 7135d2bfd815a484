#include "fusion/sim/imu_model.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "fusion/sim/rounding.h"

namespace uwbfuse::fusion::sim {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kDeg = std::numbers::pi / 180.0;


double quantize(double v, double lsb, double full_scale) {
  if (full_scale > 0.0) v = std::clamp(v, -full_scale, full_scale);
  return round_to_step(v, lsb);
}

// Scale on the diagonal, non-orthogonality off it.
Mat3 triad_error(Rng& rng, double scale_sigma, double misalign_rad) {
  Mat3 T = Mat3::Identity();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) T(i, j) += (i == j ? scale_sigma : misalign_rad) * rng.normal();
  return T;
}

}  // namespace

void make_ideal(ImuModelConfig& c) {
  c.gyro_noise_density.setZero();
  c.accel_noise_density.setZero();
  c.gyro_bias_sigma = c.accel_bias_sigma = 0.0;
  c.gyro_bias_walk = c.accel_bias_walk = 0.0;
  c.scale_sigma = c.misalignment_sigma_deg = 0.0;
  c.accel_lsb = c.gyro_lsb = 0.0;
  c.accel_full_scale = c.gyro_full_scale = 0.0;
  c.vibration_accel_rms = c.vibration_gyro_rms = 0.0;
}

ImuModel::ImuModel(const ImuModelConfig& config, const Motion& motion, double gravity, double t_end,
                   double time_resolution, std::uint64_t seed)
    : cfg_(config), motion_(motion), g_(gravity), t_end_(t_end), res_(time_resolution), rng_(seed) {
  // Every draw below happens whatever the parameters, so changing one error source leaves the
  // others' random numbers alone.
  Tg_ = triad_error(rng_, cfg_.scale_sigma, cfg_.misalignment_sigma_deg * kDeg);
  Ta_ = triad_error(rng_, cfg_.scale_sigma, cfg_.misalignment_sigma_deg * kDeg);
  for (int i = 0; i < 3; ++i) bg_[i] = cfg_.gyro_bias_sigma * rng_.normal();
  for (int i = 0; i < 3; ++i) ba_[i] = cfg_.accel_bias_sigma * rng_.normal();
  for (int m = 0; m < 4; ++m) {
    spread_[m] = cfg_.vibration_motor_spread * (2.0 * rng_.uniform() - 1.0);
    for (int j = 0; j < 3; ++j) {
      weight_a_[m][j] = 0.5 + 0.5 * rng_.uniform();
      weight_g_[m][j] = 0.5 + 0.5 * rng_.uniform();
      phase0_a_[m][j] = kTwoPi * rng_.uniform();
      phase0_g_[m][j] = kTwoPi * rng_.uniform();
    }
  }
  // Four incommensurate sinusoids sum_m w_m sin(.) have RMS sqrt(sum w_m^2 / 2): normalise to
  // the configured RMS per axis.
  for (int j = 0; j < 3; ++j) {
    double sa = 0.0, sg = 0.0;
    for (int m = 0; m < 4; ++m) {
      sa += weight_a_[m][j] * weight_a_[m][j] / 2.0;
      sg += weight_g_[m][j] * weight_g_[m][j] / 2.0;
    }
    const double axis = j == 2 ? 1.0 : cfg_.vibration_xy_ratio;
    norm_a_[j] = axis * cfg_.vibration_accel_rms / std::sqrt(sa);
    norm_g_[j] = axis * cfg_.vibration_gyro_rms / std::sqrt(sg);
  }
  advance();
}

ImuModel::Sample ImuModel::take() {
  Sample s = *ready_;
  advance();
  return s;
}

void ImuModel::advance() {
  ready_.reset();
  const double dt = 1.0 / cfg_.rate_hz;
  const double sq_rate = std::sqrt(cfg_.rate_hz);
  while (true) {
    const double t = static_cast<double>(k_) / cfg_.rate_hz;   // the motion's time
    const double stamp = round_to_step(t + cfg_.time_offset_s, res_);
    ++k_;
    if (stamp > t_end_) return;

    Vec3 ng, na, wg, wa;
    for (int i = 0; i < 3; ++i) ng[i] = cfg_.gyro_noise_density[i] * sq_rate * rng_.normal();
    for (int i = 0; i < 3; ++i) na[i] = cfg_.accel_noise_density[i] * sq_rate * rng_.normal();
    for (int i = 0; i < 3; ++i) wg[i] = cfg_.gyro_bias_walk * std::sqrt(dt) * rng_.normal();
    for (int i = 0; i < 3; ++i) wa[i] = cfg_.accel_bias_walk * std::sqrt(dt) * rng_.normal();
    const double u_drop = rng_.uniform();

    // Motor phases advance at every base sample, dropped or not: the motors keep spinning.
    const double rotor = motion_.rotor_speed(t);
    Vec3 vib_a = Vec3::Zero(), vib_g = Vec3::Zero();
    for (int m = 0; m < 4; ++m) {
      for (int j = 0; j < 3; ++j) {
        vib_a[j] += weight_a_[m][j] * std::sin(phase_[m] + phase0_a_[m][j]);
        vib_g[j] += weight_g_[m][j] * std::sin(phase_[m] + phase0_g_[m][j]);
      }
      phase_[m] = std::fmod(phase_[m] + kTwoPi * cfg_.vibration_hover_hz * rotor * (1.0 + spread_[m]) * dt, kTwoPi);
    }
    vib_a = (rotor * rotor) * vib_a.cwiseProduct(norm_a_);
    vib_g = (rotor * rotor) * vib_g.cwiseProduct(norm_g_);

    const Vec3 bg = bg_, ba = ba_;  // the bias during this sample; the walk moves it afterwards
    bg_ += wg;
    ba_ += wa;

    const double p_drop =
        cfg_.drop_probability_max * 0.5 * (1.0 - std::cos(kTwoPi * t / cfg_.drop_period_s));
    const bool drop = !dropped_last_ && u_drop < p_drop;
    dropped_last_ = drop;
    if (drop || stamp < 0.0) continue;

    const Kinematics kin = motion_.at(t);
    const Vec3 f = kin.R.transpose() * (kin.a + Vec3(0.0, 0.0, g_));
    Sample s;
    s.true_t = t;
    s.imu.t = stamp;
    s.imu.acc = Ta_ * (f + vib_a) + ba + na;
    s.imu.gyro = Tg_ * (kin.omega_b + vib_g) + bg + ng;
    for (int i = 0; i < 3; ++i) {
      s.imu.acc[i] = quantize(s.imu.acc[i], cfg_.accel_lsb, cfg_.accel_full_scale);
      s.imu.gyro[i] = quantize(s.imu.gyro[i], cfg_.gyro_lsb, cfg_.gyro_full_scale);
    }
    ready_ = s;
    return;
  }
}

}  // namespace uwbfuse::fusion::sim
