#pragma once
// One tag's fixed-interval smoother for offline reprocessing (`replay --smooth`): collects the
// engine's filter nodes (NodeSink), and when its window is full or the recording ends, runs the
// RTS backward pass over them and hands out the smoothed fused fixes, one per fused fix the
// engine emitted, in the same order.
//
// Memory: the nodes of one window are held (one IMU node is sizeof(ImuNode), about 15 KB, one
// track node about 5.6 KB; the engine makes one of each per range epoch plus one per update in
// between, such as a zero-velocity update). A window closes when its nodes reach `window_bytes`; the next window
// starts a new chain (its first fix is as good as the forward filter's, and the previous window's
// last fix equals the forward filter's), so any length of recording smooths in bounded memory.
#include <cstddef>
#include <deque>
#include <vector>

#include "fusion/smoother/node_sink.h"
#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::smoother {

class TagSmoother final : public NodeSink {
 public:
  explicit TagSmoother(std::size_t window_bytes);

  void imu_node(const ImuNode& node, bool emits_fix) override;
  void track_node(const TrackNode& node, bool emits_fix) override;
  void set_lever_arm(const Vec3& lever) override { lever_ = lever; }

  // Smooths the open window (end of the recording).
  void finish() { close_window(); }

  // Smoothed fused fixes not yet taken, oldest first (one per emitted fused fix).
  std::deque<Fix>& ready() { return ready_; }

  std::size_t held_bytes() const;
  long windows() const { return windows_; }          // windows smoothed so far
  long nodes() const { return nodes_; }              // nodes received in total
  long skipped_links() const { return skipped_; }    // links not smoothed (P_pred not positive definite)

 private:
  enum class List { Imu, Track };
  struct Output {
    List list;          // which node list
    std::size_t node;   // index into it
  };
  template <class Node>
  void add(std::vector<Node>& list, const Node& node, List which, bool emits_fix);
  void close_window();

  std::size_t window_bytes_;
  Vec3 lever_ = Vec3::Zero();
  std::vector<ImuNode> imu_;
  std::vector<TrackNode> track_;
  std::vector<Output> outputs_;
  std::deque<Fix> ready_;
  long windows_ = 0;
  long nodes_ = 0;
  long skipped_ = 0;
};

}  // namespace uwbfuse::fusion::smoother
