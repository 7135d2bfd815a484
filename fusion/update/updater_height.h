#pragma once
// A tag at a known height (TagConfig::tag_height: a cart's antenna, the paper's table): the
// pseudo-measurement "the antenna is at height h" with a few mm of sigma. Only when configured:
// the estimator never assumes a height by itself.
#include "fusion/state/lever_arm.h"
#include "fusion/state/state_helper.h"

namespace uwbfuse::fusion::update {

inline core::UpdateResult update_height(state::ImuState& s, double height, double sigma, const Vec3& lever) {
  using namespace state;
  const Eigen::Matrix<double, 1, kDim> H = antenna_jacobian(s.x, lever).row(2);
  Eigen::Matrix<double, 1, 1> r, R;
  r << height - antenna_position(s.x, lever).z();
  R << sigma * sigma;
  return StateHelper::update<1>(s, r, H, R, 0.0);
}

}  // namespace uwbfuse::fusion::update
