#pragma once
// How noisy this tag's ranges really are, learnt from the track's own innovations: the
// configured range sigma is a line-of-sight DW1000's, but a site adds its own (multipath, a
// fast tag's timing, an antenna's orientation). Only the short side counts: NLOS lengthens
// ranges, so ranges that come out shorter than predicted carry the site's real noise without
// its outliers. Over each full window, the median |nu| of the short ranges should be 0.674
// (half-normal); the scale k on every range's sigma moves halfway (in log) towards what makes it
// so, within [1, kMax]. It starts at 1 and never goes below: the configuration is a floor.
#include <algorithm>
#include <array>
#include <cmath>

namespace uwbfuse::fusion::engine {

class RangeNoiseScale {
 public:
  static constexpr int kWindow = 48;     // short ranges per step
  static constexpr double kMax = 4.0;
  static constexpr double kHalfNormalMedian = 0.674;

  // nu: the range's normalised residual under the current scale; gated ranges are left out.
  void add(double nu, bool gated) {
    if (gated || !(nu < 0.0)) return;
    short_[n_++] = -nu;
    if (n_ < kWindow) return;
    std::nth_element(short_.begin(), short_.begin() + kWindow / 2, short_.end());
    const double m = short_[kWindow / 2] / kHalfNormalMedian;
    scale_ = std::clamp(scale_ * std::sqrt(m), 1.0, kMax);
    n_ = 0;
  }
  double scale() const { return scale_; }

 private:
  std::array<double, kWindow> short_{};
  int n_ = 0;
  double scale_ = 1.0;
};

}  // namespace uwbfuse::fusion::engine
