#pragma once
// The two filters the engine's fused fixes come from, as RTS smoother models.
#include "fusion/filter/range_track.h"
#include "fusion/smoother/rts_smoother.h"
#include "fusion/state/imu_state.h"

namespace uwbfuse::fusion::smoother {

// The UWB/IMU error-state EKF: the smoother runs on the error state (dimension state::kDim)
// around the filtered nominal state; (+) is state::inject, (-) is state::difference.
struct ErrorStateModel {
  static constexpr int kDim = state::kDim;
  using Point = state::Nominal;
  using Vec = Eigen::Matrix<double, kDim, 1>;
  static Point retract(const Point& x, const Vec& dx) {
    Point y = x;
    state::inject(y, dx);
    return y;
  }
  static Vec local(const Point& y, const Point& x) { return state::difference(y, x); }
};

// The range-only track is linear in its own state (its dynamics: the smoother needs no
// measurement model).
using TrackModel = LinearModel<filter::RangeTrack::kN>;

using ImuNode = RtsNode<ErrorStateModel>;
using TrackNode = RtsNode<TrackModel>;

}  // namespace uwbfuse::fusion::smoother
