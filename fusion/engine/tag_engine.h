#pragma once
// The per-tag estimator as the server and replay use it: IMU calibration applied, the UWB-only
// solver, and the EKF. Pure: inputs in time order in, fixes out; no I/O, clocks or threads.
#include <array>
#include <limits>
#include <memory>
#include <span>

#include "fusion/engine/tag_config.h"
#include "fusion/types/measurements.h"

namespace uwbfuse::fusion {

namespace smoother {
class NodeSink;
}

// What the engine has dropped or done, for health reporting (all counts since construction).
struct EngineCounters {
  long bad_epochs = 0;        // epochs with invalid ranges/anchor indices/non-monotonic time
  long bad_imu = 0;           // non-finite or out-of-order IMU samples
  long uwb_failures = 0;      // epochs without a UWB-only fix (too few ranges, degenerate, ...)
  long ekf_resets = 0;        // recovery resets of the selected filter
  long zupts = 0;             // static updates applied
  long ranges_gated = 0;      // raw ranges the tight update's NIS gate rejected (NLOS, outliers)
};

// The selected filter's estimate of the tag's common range offset (TagConfig::
// estimate_range_offset): what an antenna-delay calibration of this tag would remove.
struct RangeOffsetEstimate {
  bool estimated = false;  // false: not estimated (off, loose coupling, or no IMU filter yet)
  double c = 0.0;          // m, added to every raw range (1 DW1000 antenna-delay tick = 4.69 mm)
  double sigma = 0.0;      // m
};

// The selected filter's per-anchor range biases (TagConfig::estimate_anchor_biases), in the
// engine's anchor order: what each anchor adds to its ranges beyond the tag's common offset c.
struct AnchorBiasEstimate {
  int n = 0;  // 0: not estimated (off, loose coupling, or no IMU filter yet)
  std::array<double, kMaxAnchors> b{};      // m
  std::array<double, kMaxAnchors> sigma{};  // m
};

class TagEngine {
 public:
  TagEngine(std::span<const Vec3> anchors, const TagConfig& config);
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
