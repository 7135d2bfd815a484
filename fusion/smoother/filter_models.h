#pragma once
// The two filters the engine's fused fixes come from, as RTS smoother models.
#include "fusion/ekf/constant_velocity_filter.h"
#include "fusion/ekf/state.h"
#include "fusion/rangeonly/range_only_filter.h"
#include "fusion/smoother/rts_smoother.h"

namespace uwbfuse::fusion::smoother {

// The UWB/IMU error-state EKF: the smoother runs on the error state (dimension ekf::kErr) around
// the filtered nominal state; (+) is ekf::inject, (-) is ekf::difference.
struct ErrorStateModel {
  static constexpr int kDim = ekf::kErr;
  using Point = ekf::Nominal;
  using Vec = Eigen::Matrix<double, kDim, 1>;
  static Point retract(const Point& x, const Vec& dx) {
    Point y = x;
    ekf::inject(y, dx);
    return y;
  }
  static Vec local(const Point& y, const Point& x) { return ekf::difference(y, x); }
};

// The range-only filters are linear in their own state (their dynamics; the smoother needs no
// measurement model): the loose constant-velocity filter [p v] and the tight one [p v b_k].
using RangeOnlyModel = LinearModel<ekf::ConstantVelocityFilter::kDim>;
using TightRangeOnlyModel = LinearModel<rangeonly::RangeOnlyFilter::kN>;

using ImuNode = RtsNode<ErrorStateModel>;
using RangeOnlyNode = RtsNode<RangeOnlyModel>;
using TightRangeOnlyNode = RtsNode<TightRangeOnlyModel>;

}  // namespace uwbfuse::fusion::smoother
