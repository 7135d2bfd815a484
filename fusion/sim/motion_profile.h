#pragma once
// How far along a move a vehicle is at time t: a cruise profile. The rate ramps from rest up to
// a cruise rate, stays there, and ramps back down to rest; each ramp follows the minimum-snap
// polynomial s(tau) = 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7 in the RATE, so acceleration, jerk
// and snap are zero where the ramps meet rest and cruise: position is C4, and a multirotor whose
// attitude follows its acceleration turns with a continuous angular rate. A move too short to
// reach the cruise rate ramps up and straight down again at a lower peak. Every move of the site
// scenarios (drives, turns in place, mast lifts, drone legs) uses it.
#include <algorithm>
#include <array>
#include <cmath>

#include "fusion/sim/jet.h"

namespace uwbfuse::fusion::sim {

// The rate ramp s(tau) (0 -> 1), its peak slope (at tau = 1/2), and its integral S(tau) (S(1) = 1/2).
inline constexpr double kRampPeakSlope = 35.0 / 16.0;
inline Jet ramp_rate(const Jet& tau) {
  static constexpr std::array<double, 8> a{0.0, 0.0, 0.0, 0.0, 35.0, -84.0, 70.0, -20.0};
  return polynomial(a, tau);
}
inline Jet ramp_integral(const Jet& tau) {
  static constexpr std::array<double, 9> a{0.0, 0.0, 0.0, 0.0, 0.0, 7.0, -14.0, 10.0, -2.5};
  return polynomial(a, tau);
}

class CruiseProfile {
 public:
  CruiseProfile() = default;
  // distance >= 0 (any unit), rate within max_rate (unit/s), acceleration within max_accel.
  CruiseProfile(double distance, double max_rate, double max_accel) : d_(distance) {
    rate_ = max_rate;
    ramp_ = kRampPeakSlope * max_rate / max_accel;
    if (d_ < rate_ * ramp_) {  // no cruise: the two ramps meet at a lower peak rate
      rate_ = std::sqrt(d_ * max_accel / kRampPeakSlope);
      ramp_ = kRampPeakSlope * rate_ / max_accel;
    }
    T_ = d_ > 0.0 ? 2.0 * ramp_ + (d_ - rate_ * ramp_) / rate_ : 0.0;
  }
  double duration() const { return T_; }
  double distance() const { return d_; }
  double peak_rate() const { return rate_; }

  // Position along the move at time t since its start (clamped to [0, duration]).
  Jet at(const Jet& t) const {
    const double tv = t.value();
    if (tv <= 0.0 || T_ <= 0.0) return Jet(0.0);
    if (tv >= T_) return Jet(d_);
    if (tv < ramp_) return rate_ * ramp_ * ramp_integral(t / ramp_);
    if (tv > T_ - ramp_) return Jet(d_) - rate_ * ramp_ * ramp_integral((Jet(T_) - t) / ramp_);
    return Jet(0.5 * rate_ * ramp_) + rate_ * (t - Jet(ramp_));
  }

 private:
  double d_ = 0.0, rate_ = 0.0, ramp_ = 0.0, T_ = 0.0;
};

}  // namespace uwbfuse::fusion::sim
