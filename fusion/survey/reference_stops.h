#pragma once
// Reference stops in a recording: stretches where a tag's known position (the recording's truth,
// from a motion-capture system or a surveyed point) stays put long enough to calibrate its
// antenna delay on, as if it had been set on a surveyed point ("stand T0 on P1 for 10 s").
#include <optional>

#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::survey {

struct ReferenceStopConfig {
  double radius_m = 0.01;        // m: a stop's samples all lie within this of its first one
  double min_duration_s = 5.0;   // s: shorter stretches are passing moments, not stops
};

struct ReferenceStop {
  double t0 = 0.0, t1 = 0.0;   // s, first and last truth sample of the stop
  Vec3 p = Vec3::Zero();       // m, the mean of its samples
  int samples = 0;
};

class ReferenceStopDetector {
 public:
  explicit ReferenceStopDetector(ReferenceStopConfig c = {}) : c_(c) {}
  // One truth sample, in time order. Returns the stop the tag just left, if it lasted long enough.
  std::optional<ReferenceStop> add(double t, const Vec3& p);
  // The stop the input ends in, if any.
  std::optional<ReferenceStop> finish();
  // Whether the tag may be on a stop at time t: inside the stretch being watched.
  bool watching(double t) const { return n_ > 0 && t >= t0_; }
  double watching_since() const { return t0_; }  // s, the first sample of the stretch watched

 private:
  std::optional<ReferenceStop> close();
  ReferenceStopConfig c_;
  Vec3 first_ = Vec3::Zero(), sum_ = Vec3::Zero();
  double t0_ = 0.0, t1_ = 0.0;
  int n_ = 0;
};

}  // namespace uwbfuse::fusion::survey
