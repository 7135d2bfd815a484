#pragma once
// The live tag-delay calibration (the dashboard's wizard, POST /api/v1/calibration/tag-delay):
// a tag stands on a known point for duration_s; the fusion thread hands this job every
// measurement while it runs, the job keeps that tag's raw ranges per anchor (bounded), then
// solves fusion::survey::calibrate_tag_delay with the anchors' delays in force at the start.
// Request threads start it and read its state; the fusion thread is the only one that collects.
// The fusion thread's cost while no job runs: one atomic load per measurement.
#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "drivers/measurement.h"
#include "fusion/survey/antenna_delay.h"
#include "server/pipeline/antenna_delays.h"

namespace uwbfuse::pipeline {

struct TagDelayRequest {
  std::string tag;
  fusion::Vec3 point = fusion::Vec3::Zero();  // m, where the tag stands
  std::string point_name;                     // for people ("P1", or "x, y, z")
  double duration_s = 10.0;
};

enum class TagDelayState { Idle, Waiting, Collecting, Done, Failed };
const char* to_string(TagDelayState s);

class TagDelayJob {
 public:
  static constexpr std::size_t kMaxRangesPerAnchor = 4096;  // ~7 min at 10 Hz; more are counted, not kept

  // A request thread: false (and `why`) when a job is already collecting.
  bool start(const TagDelayRequest& request, std::string& why);
  // Cancels a running job (it becomes Idle); a finished result stays until the next start.
  void cancel();

  // The fusion thread: call observe() only when active() (one atomic load on the hot path).
  bool active() const { return active_.load(std::memory_order_acquire); }
  // `anchors` / `delays`: the fusion stage's, read when a waiting job begins. `m`'s time is the
  // job's clock: a range epoch of the tag at t0 begins it; duration_s later it is solved. Without
  // any range of the tag for duration_s + 10 s, it fails saying so.
  void observe(const drivers::Measurement& m, const std::vector<drivers::AnchorPosition>& anchors,
               const AntennaDelays& delays);

  // The state, progress and result (docs/api.md, GET /api/v1/calibration/tag-delay). Thread-safe.
  nlohmann::json status() const;
  // The finished result, if the last job is Done with a delay.
  struct Result {
    std::string tag;
    fusion::survey::DelayEstimate delay;
    std::string point_name;
  };
  std::optional<Result> result() const;

 private:
  void begin(double t, const std::vector<drivers::AnchorPosition>& anchors, const AntennaDelays& delays);
  void finish();

  mutable std::mutex mu_;
  std::atomic<bool> active_{false};
  TagDelayState state_ = TagDelayState::Idle;
  TagDelayRequest request_;
  double t0_ = 0.0, t_last_ = 0.0, requested_at_ = 0.0;
  bool have_requested_at_ = false;
  std::vector<std::string> anchor_ids_;
  std::vector<fusion::Vec3> anchor_positions_;
  std::vector<double> anchor_delays_;
  std::vector<std::vector<double>> ranges_;  // per anchor, m, raw (as the device reported them)
  std::uint64_t epochs_ = 0, ranges_total_ = 0, dropped_full_ = 0, unknown_anchor_ = 0;
  std::string failure_;
  nlohmann::json result_json_;  // set when Done or Failed after solving (tag_delay_json)
  std::optional<Result> result_;
};

}  // namespace uwbfuse::pipeline
