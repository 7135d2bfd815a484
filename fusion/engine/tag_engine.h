#pragma once
// The per-tag estimator as the server and replay use it: IMU calibration applied, the UWB-only
// solver, and the EKF. Pure: inputs in time order in, fixes out; no I/O, clocks or threads.
#include <array>
#include <limits>
#include <memory>
#include <span>

#include "fusion/ekf/constant_velocity_filter.h"
#include "fusion/ekf/imu_ekf.h"
#include "fusion/ekf/static_detector.h"
#include "fusion/types/measurements.h"

namespace uwbfuse::fusion {

namespace smoother {
class NodeSink;
}

struct EngineConfig {
  // Known tag height (m) for 2D solutions; NaN means "use the mean anchor height" (the paper's
  // coplanar set-up). Fusion modules may add fields; every field has a working default.
  double tag_height = std::numeric_limits<double>::quiet_NaN();
  bool use_imu = true;

  // m, one range's total error (LS/GN weights, fix covariance); the tight update's R is
  // ekf.range_sigma (white noise only: the common offset is estimated).
  double range_sigma = 0.10;
  // true: the EKF corrects with each raw range (gated one by one); false: with the UWB-only fix
  // (the paper's loose coupling). Tight is the default: it rejects a single NLOS range.
  bool tight_coupling = true;
  // Estimate the tag's common range offset (uncalibrated tag antenna delay) as a 16th EKF state,
  // so an uncalibrated tag just works. Tight coupling sees it in every epoch (one redundant
  // range); loose coupling (2D only) through the exact fix model h(p, c), and only once the drives
  // between stops have shown it (docs/fusion.md). false with loose coupling: the paper's scheme.
  bool estimate_range_offset = true;
  // Estimate a range bias b_k per anchor as well (ekf.anchor_biases, docs/fusion.md): for anchors
  // whose own antenna delays are not calibrated to the tag's c. Tight coupling only; off by
  // default (the prior ekf.init_sigma_anchor_bias, 1 cm, splits c + b_k: only the sum is seen).
  bool estimate_anchor_biases = false;
  int yaw_hypotheses = 8;        // heading is unobservable at start: one EKF per initial heading
  // Once the heading is resolved the bank is pruned to its best filter (steady state runs one).
  // Resolved: for `prune_epochs` consecutive range epochs with the same best filter, its heading
  // sigma is below prune_max_yaw_sigma_deg and every other filter either trails it by at least
  // prune_score_margin (the score is a -2 log likelihood, so 10 is a likelihood ratio of about
  // e^5 = 150) or has converged to the same attitude (within prune_duplicate_deg).
  bool prune_hypotheses = true;
  int prune_epochs = 20;                 // range epochs (2 s at 10 Hz)
  double prune_score_margin = 10.0;
  double prune_max_yaw_sigma_deg = 5.0;  // deg
  double prune_duplicate_deg = 2.0;      // deg
  double output_sigma = 0.03;    // m: first fused fix only once horizontal sigma is below this
  double imu_timeout = 0.5;      // s without IMU samples -> range-only (constant-velocity) mode
  double zupt_max_speed = 0.03;  // m/s: ZUPT only if the filter agrees the target is slow
  double zupt_max_accel = 0.05;  // m/s^2: ZUPT only if the filter's world acceleration is small
  int zupt_every = 10;           // apply the static updates on every n-th IMU sample
  bool zupt = true;              // zero-velocity / zero-rate updates when the IMU is still
  ekf::ImuEkfConfig ekf;
  ekf::ConstantVelocityConfig cv;
  ekf::StaticDetectorConfig static_detector;
};

// What the engine has dropped or done, for health reporting (all counts since construction).
struct EngineCounters {
  long bad_epochs = 0;        // epochs with invalid ranges/anchor indices/non-monotonic time
  long bad_imu = 0;           // non-finite or out-of-order IMU samples
  long uwb_failures = 0;      // epochs without a UWB-only fix (too few ranges, degenerate, ...)
  long ekf_resets = 0;        // recovery resets of the selected filter
  long zupts = 0;             // static updates applied
  long ranges_gated = 0;      // raw ranges the tight update's NIS gate rejected (NLOS, outliers)
};

// The selected filter's estimate of the tag's common range offset (EngineConfig::
// estimate_range_offset): what an antenna-delay calibration of this tag would remove.
struct RangeOffsetEstimate {
  bool estimated = false;  // false: not estimated (off, loose coupling, or no IMU filter yet)
  double c = 0.0;          // m, added to every raw range (1 DW1000 antenna-delay tick = 4.69 mm)
  double sigma = 0.0;      // m
};

// The selected filter's per-anchor range biases (EngineConfig::estimate_anchor_biases), in the
// engine's anchor order: what each anchor adds to its ranges beyond the tag's common offset c.
struct AnchorBiasEstimate {
  int n = 0;  // 0: not estimated (off, loose coupling, or no IMU filter yet)
  std::array<double, kMaxAnchors> b{};      // m
  std::array<double, kMaxAnchors> sigma{};  // m
};

class TagEngine {
 public:
  TagEngine(std::span<const Vec3> anchors, const EngineConfig& config);
  ~TagEngine();
  TagEngine(TagEngine&&) noexcept;
  TagEngine& operator=(TagEngine&&) noexcept;

  // One ranging epoch: yields the UWB-only fix (if the geometry allows one) and, once the filter
  // is initialised, the fused fix at the same time.
  FixBatch add_ranges(const RangeEpoch& epoch);
  // One IMU sample: propagates the filter; yields no fix.
  FixBatch add_imu(const ImuSample& sample);

  const EngineCounters& counters() const;
  RangeOffsetEstimate range_offset() const;
  AnchorBiasEstimate anchor_biases() const;

  // Offline smoothing (`replay --smooth`; not with estimate_anchor_biases, whose states the
  // smoother's 16-state nodes do not carry: replay refuses the combination): reports every node
  // of the filters the fused fixes come from to `sink` (not owned; must outlive the engine's use; null detaches). Costs one 15x15
  // product per IMU sample and filter while attached; the live server never attaches one.
  void set_node_sink(smoother::NodeSink* sink);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace uwbfuse::fusion
