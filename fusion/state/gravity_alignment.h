#pragma once
// Initial attitude from gravity: a still IMU measures f_b = R^T (0, 0, g), which fixes roll and
// pitch; heading (yaw) is unobservable from gravity and is supplied by the caller.
#include <cmath>

#include "fusion/state/imu_state.h"

namespace uwbfuse::fusion::state {

// R = Rz(yaw) Ry(pitch) Rx(roll), with roll = atan2(fy, fz), pitch = atan2(-fx, |(fy, fz)|).
inline Quat attitude_from_gravity(const Vec3& mean_acc, double yaw) {
  const double roll = std::atan2(mean_acc.y(), mean_acc.z());
  const double pitch = std::atan2(-mean_acc.x(), std::hypot(mean_acc.y(), mean_acc.z()));
  return (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
          Eigen::AngleAxisd(roll, Vec3::UnitX()))
      .normalized();
}

}  // namespace uwbfuse::fusion::state
