#pragma once
// Whether a filter still agrees with the ranges, from its own innovations (per tag, per
// filter): the last `window` ranges' normalised residuals nu (+: the range is longer than
// predicted). NLOS only ever lengthens a range, so a burst of gated long ranges, even on half
// the anchors at once (a rack between the tag and three of six anchors), says nothing against
// the filter, while ranges that are too short cannot be NLOS: they are the evidence. Verdicts:
// - lost: at least `lost_fraction` of a full window is too short beyond the gate, or the last
//   `lost_run` ranges were all gated with at least a third of them too short. The estimate and
//   the ranges disagree: gating them forever would let the track run away, so the owner
//   re-initialises it from a robust multilateration.
// - inconsistent: the short side's spread is too large for the filter's covariance: the median
//   |nu| of the ranges that came out short should be 0.674 (half-normal) and is above
//   `inconsistent_median` (the covariance is too small by 2.5x or more). The owner inflates the
//   covariance so it covers the error again.
// Medians and counts, so that a few outliers decide nothing.
#include <algorithm>
#include <array>
#include <cmath>

namespace uwbfuse::fusion::engine {

struct IntegrityConfig {
  int window = 24;                  // ranges (at most kMaxWindow)
  double lost_fraction = 0.25;      // too-short gated fraction of a full window
  int lost_run = 16;                // consecutive gated ranges
  double inconsistent_median = 1.7; // median |nu| of the short ranges
  int min_short = 8;                // short ranges needed for the median
};

class IntegrityMonitor {
 public:
  static constexpr int kMaxWindow = 64;

  explicit IntegrityMonitor(const IntegrityConfig& c = {}) : cfg_(c) { cfg_.window = std::clamp(cfg_.window, 4, kMaxWindow); }

  void add(double nu, bool gated) {
    if (n_ == cfg_.window) {
      // Forget the oldest.
      const double old = nu_[head_];
      if (gated_[head_] && old < 0.0) --short_gated_;
    }
    nu_[head_] = nu;
    gated_[head_] = gated;
    if (gated && nu < 0.0) ++short_gated_;
    head_ = (head_ + 1) % cfg_.window;
    n_ = std::min(n_ + 1, cfg_.window);
    if (gated) {
      ++run_;
      if (nu < 0.0) ++run_short_;
    } else {
      run_ = run_short_ = 0;
    }
  }
  void clear() { n_ = head_ = run_ = run_short_ = short_gated_ = 0; }

  bool full() const { return n_ == cfg_.window; }
  double short_gated_fraction() const { return n_ > 0 ? static_cast<double>(short_gated_) / n_ : 0.0; }
  bool lost() const {
    return (full() && short_gated_fraction() >= cfg_.lost_fraction) ||
           (run_ >= cfg_.lost_run && 3 * run_short_ >= run_);
  }
  // The median |nu| of the window's short ranges (nu < 0); 0 when there are too few of them.
  double short_median() const {
    std::array<double, kMaxWindow> v;
    int m = 0;
    for (int i = 0; i < n_; ++i)
      if (nu_[i] < 0.0) v[m++] = -nu_[i];
    if (m < cfg_.min_short) return 0.0;
    std::nth_element(v.begin(), v.begin() + m / 2, v.begin() + m);
    return v[m / 2];
  }
  bool inconsistent() const { return full() && !lost() && short_median() > cfg_.inconsistent_median; }

 private:
  IntegrityConfig cfg_;
  std::array<double, kMaxWindow> nu_{};
  std::array<bool, kMaxWindow> gated_{};
  int head_ = 0, n_ = 0, run_ = 0, run_short_ = 0, short_gated_ = 0;
};

}  // namespace uwbfuse::fusion::engine
