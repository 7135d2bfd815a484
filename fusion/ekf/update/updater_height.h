#pragma once
// Height constraint: with coplanar anchors z is unobservable from ranges (the range gradient
// has no z component at the anchors' height), so without help the IMU's vertical drift is
// unchecked. A pseudo-measurement "the antenna is at the known tag height", sigma a few mm,
// pins it: z = (p + R l)_z (lever_arm.h).
#include "fusion/ekf/lever_arm.h"
#include "fusion/ekf/update/kalman_update.h"

namespace uwbfuse::fusion::ekf {

inline UpdateResult update_height(State& s, double height, double sigma, const Vec3& lever = Vec3::Zero()) {
  const Eigen::Matrix<double, 1, kErr> H = antenna_jacobian(s.x, lever).row(2);
  Eigen::Matrix<double, 1, 1> r, R;
  r << height - antenna_position(s.x, lever).z();
  R << sigma * sigma;
  return kalman_update<1>(s, r, H, R, 0.0);
}

}  // namespace uwbfuse::fusion::ekf
