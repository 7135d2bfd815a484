#pragma once
// The live anchor survey (POST /api/v1/survey, docs/commissioning.md "Live survey"): one job at a
// time collects the running sources' anchor-to-anchor ranges for a duration on the measurement
// clock, then solves them with the same collector and solver as `uwbfuse survey`
// (fusion/survey/survey_collector.h, anchor_survey.h) on its own thread, so neither the fusion
// thread nor a request waits for the solver.
// The fusion thread hands every range to on_anchor_range() as it is received, behind one atomic
// load while no survey collects. The samples are capped (Options::max_samples, over-cap dropped
// and counted). The wall clock ends a survey that hears nothing (no_ranges_timeout_s: a verdict,
// not a hang) and one whose measurement clock stalls (duration + wall_grace_s: solved with what
// came, with a warning).
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "drivers/measurement.h"
#include "fusion/survey/survey_collector.h"
#include "server/api/survey_control.h"

namespace uwbfuse::pipeline {

struct SurveyJobCounters {
  std::uint64_t ranges_collected = 0;   // kept for a solve, over all jobs
  std::uint64_t ranges_over_cap = 0;    // dropped: the job's sample cap was reached
  std::uint64_t ranges_rejected = 0;    // same anchor, distance out of range, or no finite time
  std::uint64_t done = 0, failed = 0, cancelled = 0;  // jobs by outcome
};

class SurveyJob final : public server::api::SurveyControl {
 public:
  struct Options {
    double no_ranges_timeout_s = 30.0;   // wall s without a single range: failed (at most the duration)
    double wall_grace_s = 30.0;          // wall s past the duration before a stalled clock ends it
    std::size_t max_samples = 200000;    // per job (1.6 MB)
  };
  SurveyJob() : SurveyJob(Options{}) {}
  explicit SurveyJob(Options options) : opt_(options) {}
  ~SurveyJob() override;
  SurveyJob(const SurveyJob&) = delete;
  SurveyJob& operator=(const SurveyJob&) = delete;

  // ---- the fusion thread ----
  bool collecting() const { return collecting_.load(std::memory_order_acquire); }
  void on_anchor_range(const drivers::InterAnchorRange& r);

  // ---- request threads (SurveyControl) ----
  bool start(server::api::SurveyRequest request) override;
  nlohmann::json status() const override;
  bool cancel() override;
  server::api::SurveyApply take_apply(const std::vector<drivers::AnchorPosition>& current) override;

  // health's "survey": state and progress only.
  nlohmann::json health() const;
  SurveyJobCounters counters() const;

 private:
  enum class State { Idle, Collecting, Solving, Done, Failed, Cancelled };
  static const char* to_string(State s);
  using Clock = std::chrono::steady_clock;

  void run();                           // the job's thread
  void finish(State state, std::string message);  // under mu_
  double progress_locked() const;

  const Options opt_;
  std::atomic<bool> collecting_{false};
  std::mutex start_mu_;                 // one start() at a time (it may join the last job's thread)
  mutable std::mutex mu_;
  std::condition_variable wake_;
  std::thread thread_;

  // Under mu_.
  State state_ = State::Idle;
  server::api::SurveyRequest request_;
  fusion::survey::SurveyCollector collector_{0};
  Clock::time_point started_{}, finished_{};
  std::int64_t started_ts_ = 0;         // epoch ms
  double t_first_ = 0, t_last_ = 0;     // measurement clock, s
  bool heard_ = false;                  // t_first_ is set
  bool clock_full_ = false;             // the measurement clock covered the duration
  bool cancel_ = false;
  std::uint64_t late_ = 0;              // ranges past the duration (not collected)
  std::uint64_t no_time_ = 0;
  std::string message_;                 // failed / cancelled: why; done: empty
  nlohmann::json pairs_ = nlohmann::json::array();   // the last collection's pairs, kept past the solve
  std::vector<std::string> anchors_seen_;
  nlohmann::json result_;               // null until solved
  std::vector<drivers::AnchorPosition> layout_;
  bool applied_ = false;
  SurveyJobCounters counters_;
};

}  // namespace uwbfuse::pipeline
