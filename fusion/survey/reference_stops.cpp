#include "fusion/survey/reference_stops.h"

namespace uwbfuse::fusion::survey {

std::optional<ReferenceStop> ReferenceStopDetector::add(double t, const Vec3& p) {
  std::optional<ReferenceStop> left;
  if (n_ > 0 && (p - first_).norm() > c_.radius_m) left = close();
  if (n_ == 0) {
    first_ = p;
    sum_.setZero();
    t0_ = t;
  }
  sum_ += p;
  t1_ = t;
  ++n_;
  return left;
}

std::optional<ReferenceStop> ReferenceStopDetector::finish() { return close(); }

std::optional<ReferenceStop> ReferenceStopDetector::close() {
  std::optional<ReferenceStop> out;
  if (n_ > 0 && t1_ - t0_ >= c_.min_duration_s) out = ReferenceStop{t0_, t1_, sum_ / n_, n_};
  n_ = 0;
  return out;
}

}  // namespace uwbfuse::fusion::survey
