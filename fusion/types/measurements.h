#pragma once
// Measurement and fix types shared by every fusion module. Plain data, fixed size: the hot path
// never allocates. Frames: positions are in the anchors' frame (right-handed, z up, metres); IMU
// samples are in the IMU's body frame (specific force in m/s^2, angular rate in rad/s).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <limits>

namespace uwbfuse::fusion {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// The most anchors one ranging epoch can carry (TREK1000 reports 4, its 8-anchor variants 8).
inline constexpr int kMaxAnchors = 8;

struct Range {
  int anchor = 0;   // index into the engine's anchor table
  double d = 0.0;   // metres
  // DW1000 receive diagnostics when the device reports them (NaN: not reported), dBm: the total
  // received power and the first path's. Their gap grows when the direct path is blocked (NLOS).
  double rssi = std::numeric_limits<double>::quiet_NaN();
  double fp_rssi = std::numeric_limits<double>::quiet_NaN();
};

// All ranges a tag measured in one ranging epoch, at one time.
struct RangeEpoch {
  double t = 0.0;   // seconds, on the run's clock
  int n = 0;        // valid entries in ranges
  std::array<Range, kMaxAnchors> ranges{};
};

struct ImuSample {
  double t = 0.0;   // seconds, on the run's clock
  Vec3 acc = Vec3::Zero();   // specific force, m/s^2, body frame (level and still: about 0, 0, +9.81)
  Vec3 gyro = Vec3::Zero();  // rad/s, body frame
};

enum class FixSource : std::uint8_t { Uwb, Fused };

inline constexpr const char* to_string(FixSource s) { return s == FixSource::Uwb ? "uwb" : "fused"; }

// How far a fix can be trusted (docs/fusion.md, "Quality"):
//   Ok       the estimate is consistent and its covariance is within the configured bound;
//   Degraded the covariance exceeds the bound or the anchor geometry is degenerate at the fix (a
//            direction the ranges do not constrain): use it with its covariance, not as a point;
//   Reinit   the estimator was just (re-)initialised: the first fixes of a new track.
enum class FixQuality : std::uint8_t { Ok, Degraded, Reinit };

inline constexpr const char* to_string(FixQuality q) {
  switch (q) {
    case FixQuality::Ok: return "ok";
    case FixQuality::Degraded: return "degraded";
    case FixQuality::Reinit: return "reinit";
  }
  return "ok";
}

struct Fix {
  double t = 0.0;               // seconds, on the run's clock
  FixSource source = FixSource::Uwb;
  Vec3 p = Vec3::Zero();        // metres
  Mat3 cov = Mat3::Identity();  // position covariance, m^2
  Vec3 v = Vec3::Zero();        // m/s (fused only; zero for uwb)
  FixQuality quality = FixQuality::Ok;
};

// At most two fixes come out of one input: the UWB-only solution and the fused one.
struct FixBatch {
  int n = 0;
  std::array<Fix, 2> fixes{};
  void push(const Fix& f) { if (n < 2) fixes[n++] = f; }
};

}  // namespace uwbfuse::fusion
