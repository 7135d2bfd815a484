#pragma once
// The per-tag estimator as the server and replay use it (docs/fusion.md, "Engine"): the UWB-only
// fix of each ranging cycle, the range-only track, and the UWB/IMU filter bank, with the
// supervision between them. Pure: inputs in time order in, fixes out; no I/O, clocks or threads.
//   ranges -> bias slots -> UWB-only fix (robust multilateration of the cycle)
//          -> range-only track (always; restarted from a robust multilateration when lost)
//          -> UWB/IMU bank (started from the track once the IMU gives an attitude; dropped when
//             it disagrees with the ranges or the track, started again later)
//          -> output: the IMU filter while its range likelihood holds up, else the track;
//             every fix with its covariance and quality
#include <array>
#include <memory>
#include <optional>
#include <span>

#include "fusion/engine/tag_config.h"
#include "fusion/types/measurements.h"

namespace uwbfuse::fusion {

namespace smoother {
class NodeSink;
}

// Anchors whose gated ranges are counted one by one (PUT /api/v1/anchors accepts at most 32).
inline constexpr int kCountedAnchors = 32;

// What the engine has dropped or done, for health reporting (all counts since construction).
struct EngineCounters {
  long bad_epochs = 0;           // epochs with invalid ranges/anchor indices/non-monotonic time
  long bad_imu = 0;              // non-finite or out-of-order IMU samples
  long uwb_failures = 0;         // ranging cycles without a UWB-only fix
  long ranges_gated = 0;         // ranges the output's gate rejected (NLOS, outliers)
  long ranges_downweighted = 0;  // ranges the robust weight (or the first-path diagnostic) trusted less
  // ranges_gated by the anchor's index in the engine's set (the anchor list's rejected share)
  std::array<long, kCountedAnchors> ranges_gated_by_anchor{};
  long track_starts = 0;         // range-only track (re)started from a multilateration
  long track_reopens = 0;        // its covariance reopened (residuals too large for it)
  long imu_starts = 0;           // UWB/IMU filter bank started
  long imu_drops = 0;            // UWB/IMU filter dropped (disagreed with the ranges or the track)
  long zupts = 0;                // zero-velocity updates applied to the output filter
};

// The output filter's estimate of the tag's common range offset: what an antenna-delay
// calibration of this tag would remove.
struct RangeOffsetEstimate {
  bool estimated = false;  // false: not estimated (off, or no track yet)
  double c = 0.0;          // m, added to every raw range (1 DW1000 antenna-delay tick = 4.69 mm)
  double sigma = 0.0;      // m
};

// The output filter's per-anchor range biases beyond c, in the engine's anchor order.
struct AnchorBiasEstimate {
  int n = 0;  // anchors reported (0: not estimated)
  std::array<bool, kMaxAnchors> has{};      // the anchor has a bias state
  std::array<double, kMaxAnchors> b{};      // m
  std::array<double, kMaxAnchors> sigma{};  // m
};

class TagEngine {
 public:
  TagEngine(std::span<const Vec3> anchors, const TagConfig& config);
  ~TagEngine();
  TagEngine(TagEngine&&) noexcept;
  TagEngine& operator=(TagEngine&&) noexcept;

  // One ranging epoch: yields the UWB-only fix (when its ranging cycle closes and solves) and the
  // fused fix at the same time (once a track exists).
  FixBatch add_ranges(const RangeEpoch& epoch);
  // The fused fix `epoch` would give if it came now, ahead of the IMU samples up to its time
  // that are still on their way (a gateway batches them): a copy of the output filter is
  // brought to the epoch's time with the last IMU sample held and updated with its ranges. The
  // engine does not change; the real fix comes from add_ranges once the epoch's turn comes.
  // None when there is no fused output yet or the epoch is not newer than the last one.
  std::optional<Fix> preview_ranges(const RangeEpoch& epoch) const;
  // One IMU sample: propagates the IMU filters; yields no fix.
  FixBatch add_imu(const ImuSample& sample);

  const EngineCounters& counters() const;
  RangeOffsetEstimate range_offset() const;
  AnchorBiasEstimate anchor_biases() const;
  // True while the fused output comes from the UWB/IMU filter (false: the range-only track).
  bool imu_output() const;

  // Offline smoothing (`replay --smooth`): reports every node of the filters the fused fixes come
  // from to `sink` (not owned; must outlive the engine's use; null detaches). The live server
  // never attaches one.
  void set_node_sink(smoother::NodeSink* sink);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace uwbfuse::fusion
