#pragma once
// The engine's optional hook for offline smoothing: with a sink attached, TagEngine reports
// every node of the filters its fused fixes come from (fusion/smoother/rts_smoother.h). Without
// one (the live server) the engine does no extra work.
#include "fusion/smoother/filter_models.h"

namespace uwbfuse::fusion::smoother {

class NodeSink {
 public:
  virtual ~NodeSink() = default;
  // A node of the UWB/IMU filter the engine outputs; `emits_fix`: the engine emits a fused fix
  // from this node's filtered state (the next fused fix of this tag).
  virtual void imu_node(const ImuNode& node, bool emits_fix) = 0;
  // The IMU filter's antenna lever arm (m, state/lever_arm.h): a fused fix reports the antenna,
  // not the IMU. Told once, when the sink is attached.
  virtual void set_lever_arm(const Vec3& lever) = 0;
  // A node of the range-only track (every range epoch and every update between them).
  virtual void track_node(const TrackNode& node, bool emits_fix) = 0;
};

}  // namespace uwbfuse::fusion::smoother
