#pragma once
// One event of a site scenario's stream (site_scenario.h). Besides what a recording carries, each
// event keeps what only the simulator knows (the full true state, how a range was made), so
// tests can check the models against their definitions.
#include <cstdint>

#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::sim {

// The true state at a truth event: the antenna (what the truth lines and the ranges are of) and
// the IMU body.
struct TruthState {
  Vec3 p = Vec3::Zero();        // antenna position, m
  Vec3 v = Vec3::Zero();        // antenna velocity, m/s
  Vec3 imu_p = Vec3::Zero();    // IMU position, m
  Vec3 imu_v = Vec3::Zero();    // IMU velocity, m/s
  Mat3 R = Mat3::Identity();    // IMU body -> world
  Vec3 omega_b = Vec3::Zero();  // IMU body angular rate, rad/s
};

// How one tag range was made (not written to recordings).
struct RangeTruth {
  enum class Link : std::uint8_t { Los, Outlier, Burst };
  Link link = Link::Los;
  double distance = 0.0;  // |antenna - anchor| at the range's time, m
  double bias = 0.0;      // the anchor's constant offset (common + per-anchor), m
  double noise = 0.0;     // the white noise drawn, m
  double excess = 0.0;    // NLOS excess path, m (0 when Los)
};

struct InterAnchor {
  int from = 0, to = 0;   // anchor indices
  double d = 0.0;         // m
  bool nlos = false;
};

struct SiteEvent {
  // Ties (equal t) come in this order.
  enum class Kind : std::uint8_t { Truth, Imu, Range, AnchorRange };
  Kind kind = Kind::Truth;
  double t = 0.0;           // s, the event's stamp (IMU: the IMU's own, possibly offset, stamp)
  TruthState truth;         // Kind::Truth
  ImuSample imu;            // Kind::Imu (imu.t == t)
  double imu_true_t = 0.0;  // Kind::Imu: when the motion it measures happened, s
  Range range;              // Kind::Range: anchor index ("A<k>"), d, rssi, fp_rssi
  RangeTruth range_truth;   // Kind::Range
  InterAnchor anchor_range; // Kind::AnchorRange
};

}  // namespace uwbfuse::fusion::sim
