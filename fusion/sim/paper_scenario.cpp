#include "fusion/sim/paper_scenario.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "fusion/state/imu_noise.h"
#include "fusion/sim/random.h"
#include "fusion/sim/trajectory.h"
#include "fusion/twr/dw1000_time.h"

namespace uwbfuse::fusion::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Mat3 rot_zyx(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
          Eigen::AngleAxisd(roll, Vec3::UnitX()))
      .toRotationMatrix();
}

double round_to(double v, double step) { return std::round(v / step) * step; }

// Signed 16-bit device count of `lsb` units, saturating like the device does.
double quantize_int16(double v, double lsb) {
  return std::clamp(std::round(v / lsb), -32768.0, 32767.0) * lsb;
}

// Sensor triad error: scale on the diagonal, small non-orthogonality off it.
Mat3 triad_error(Rng& rng, double scale_sigma, double misalign_rad) {
  Mat3 T = Mat3::Identity();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      T(i, j) += (i == j) ? scale_sigma * rng.normal() : misalign_rad * rng.normal();
  return T;
}

}  // namespace

struct PaperScenario::Impl {
  PaperScenarioConfig cfg;
  std::vector<Vec3> anchors{Vec3(0.0, 0.0, 0.3), Vec3(1.2, 0.0, 0.3), Vec3(0.0, 1.2, 0.3)};
  std::vector<Vec3> points;
  Trajectory traj;
  Rng rng_range, rng_imu;
  double common_offset = 0.0;       // c, m
  std::vector<double> anchor_bias;  // b_k, m
  Mat3 R_vb;                 // IMU body -> vehicle
  Mat3 Tg, Ta;               // gyro / accel triad errors
  Vec3 bg, ba;               // current biases (turn-on + random walk)
  state::ImuNoiseDensities noise = state::paper_imu_noise();
  std::uint64_t k_truth = 0, k_imu = 0, k_uwb = 0;

  static std::vector<Vec3> stops() {
    const double xy[9][2] = {{0.9, 0.9}, {0.6, 0.9}, {0.3, 0.9}, {0.3, 0.6}, {0.6, 0.6},
                             {0.9, 0.6}, {0.9, 0.3}, {0.6, 0.3}, {0.3, 0.3}};
    std::vector<Vec3> v;
    for (const auto& p : xy) v.emplace_back(p[0], p[1], 0.3);
    return v;
  }
  static TrajectoryConfig traj_config(const PaperScenarioConfig& c) {
    TrajectoryConfig t;
    if (std::isnan(c.initial_yaw_deg)) {
      Rng r(splitmix64(c.seed ^ 0x7961770000000000ull));
      t.initial_yaw = (2.0 * r.uniform() - 1.0) * std::numbers::pi;
    } else {
      t.initial_yaw = c.initial_yaw_deg * kDeg;
    }
    return t;
  }

  explicit Impl(const PaperScenarioConfig& c)
      : cfg(c),
        points(stops()),
        traj(points, traj_config(c)),
        rng_range(splitmix64(c.seed ^ 0x72616e6765000000ull)),
        rng_imu(splitmix64(c.seed ^ 0x696d750000000000ull)) {
    // Drawn in this order from the range stream (c first), so b_k do not move when c's model does.
    const double delay_error_ticks =
        cfg.tag_antenna_delay_error_ticks + cfg.tag_antenna_delay_spread_ticks * rng_range.normal();
    common_offset = twr::ticks_to_metres(delay_error_ticks);
    for (std::size_t i = 0; i < anchors.size(); ++i)
      anchor_bias.push_back(cfg.range_bias_sigma * rng_range.normal());
    R_vb = rot_zyx(cfg.mount_roll_deg * kDeg, cfg.mount_pitch_deg * kDeg, cfg.mount_yaw_deg * kDeg);
    Tg = triad_error(rng_imu, cfg.gyro_scale_sigma, cfg.axis_misalignment_sigma * kDeg);
    Ta = triad_error(rng_imu, cfg.accel_scale_sigma, cfg.axis_misalignment_sigma * kDeg);
    for (int i = 0; i < 3; ++i) {
      bg[i] = cfg.gyro_bias_sigma * kDeg * rng_imu.normal();
      ba[i] = cfg.accel_bias_sigma * rng_imu.normal();
    }
  }

  double t_of(std::uint64_t k, double rate, double offset) const {
    const double t = static_cast<double>(k) / rate + offset;
    return cfg.device_quantization ? round_to(t, 1e-3) : t;
  }

  Mat3 imu_attitude(const Pose& pose) const { return rot_zyx(0.0, 0.0, pose.yaw) * R_vb; }
  // Where the tag's antenna is: the IMU's path plus the rotated lever arm.
  Vec3 antenna(double t) const {
    const Pose pose = traj.at(t);
    return pose.p + imu_attitude(pose) * cfg.lever_arm;
  }

  void make_imu(double t, ImuSample& s) {
    const Pose pose = traj.at(t);
    const Mat3 R_wb = imu_attitude(pose);
    // Ideal readings: specific force and rate in the IMU's body frame.
    const Vec3 f = R_wb.transpose() * (pose.a + Vec3(0.0, 0.0, cfg.gravity));
    const Vec3 w = R_vb.transpose() * Vec3(0.0, 0.0, pose.yaw_rate);
    const double dt = 1.0 / cfg.imu_rate_hz;
    const double sq_rate = std::sqrt(cfg.imu_rate_hz);
    Vec3 nw, na;
    for (int i = 0; i < 3; ++i) {
      nw[i] = noise.gyro_white[i] * sq_rate * rng_imu.normal();
      na[i] = noise.accel_white[i] * sq_rate * rng_imu.normal();
    }
    s.t = t;
    s.gyro = Tg * w + bg + nw;
    s.acc = Ta * f + ba + na;
    for (int i = 0; i < 3; ++i) {
      bg[i] += noise.gyro_bias_rw[i] * std::sqrt(dt) * rng_imu.normal();
      ba[i] += noise.accel_bias_rw[i] * std::sqrt(dt) * rng_imu.normal();
    }
    if (cfg.device_quantization) {
      const double acc_lsb = 9.80665 / 16384.0;         // SC-AHRS-100D2: +-2 g in int16
      const double gyro_lsb = kDeg / 32.8;              // +-1000 deg/s in int16
      for (int i = 0; i < 3; ++i) {
        s.acc[i] = quantize_int16(s.acc[i], acc_lsb);
        s.gyro[i] = quantize_int16(s.gyro[i], gyro_lsb);
      }
    }
  }

  void make_ranges(double t, RangeEpoch& e) {
    const Vec3 p = antenna(t);
    e = RangeEpoch{};
    e.t = t;
    for (std::size_t k = 0; k < anchors.size(); ++k) {
      // Draw every random number for every anchor, used or not, so a dropout does not shift
      // the stream (the other anchors' noise stays the same when dropout changes).
      const double u_drop = rng_range.uniform();
      const double n = rng_range.normal();
      const double u_nlos = rng_range.uniform();
      const double nlos = rng_range.exponential(cfg.nlos_mean);
      if (u_drop < cfg.dropout_probability) continue;
      double d = (p - anchors[k]).norm() + common_offset + anchor_bias[k] + cfg.range_sigma * n;
      if (u_nlos < cfg.nlos_probability) d += nlos;
      d = std::max(d, 0.0);
      if (cfg.device_quantization) d = round_to(d, 1e-3);
      e.ranges[e.n++] = Range{static_cast<int>(k), d};
    }
  }
};

PaperScenario::PaperScenario(const PaperScenarioConfig& config)
    : impl_(std::make_unique<Impl>(config)) {}
PaperScenario::~PaperScenario() = default;
PaperScenario::PaperScenario(PaperScenario&&) noexcept = default;
PaperScenario& PaperScenario::operator=(PaperScenario&&) noexcept = default;

std::span<const Vec3> PaperScenario::anchors() const { return impl_->anchors; }
std::span<const Vec3> PaperScenario::reference_points() const { return impl_->points; }
double PaperScenario::duration() const { return impl_->traj.duration(); }
double PaperScenario::common_range_offset() const { return impl_->common_offset; }
std::span<const double> PaperScenario::anchor_range_offsets() const { return impl_->anchor_bias; }

bool PaperScenario::next(SimEvent& out) {
  Impl& m = *impl_;
  const double end = m.traj.duration();
  const double tt = m.t_of(m.k_truth, m.cfg.truth_rate_hz, 0.0);
  const double ti = m.t_of(m.k_imu, m.cfg.imu_rate_hz, 0.0);
  const double tu = m.t_of(m.k_uwb, m.cfg.uwb_rate_hz, m.cfg.uwb_offset_s);
  const double t = std::min({tt, ti, tu});
  if (t > end) return false;
  out = SimEvent{};
  out.t = t;
  if (tt == t) {
    out.kind = SimEvent::Kind::Truth;
    out.truth = m.antenna(t);
    ++m.k_truth;
  } else if (ti == t) {
    out.kind = SimEvent::Kind::Imu;
    m.make_imu(t, out.imu);
    ++m.k_imu;
  } else {
    out.kind = SimEvent::Kind::Ranges;
    m.make_ranges(t, out.ranges);
    ++m.k_uwb;
  }
  return true;
}

}  // namespace uwbfuse::fusion::sim
