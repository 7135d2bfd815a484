#pragma once
// Where every fix goes once the engine made it: a FixRecord (with its reference point and error
// when the truth is known) to the store, and the same fix as a message to the WebSocket hub.
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "fusion/types/measurements.h"
#include "server/pipeline/current_run.h"
#include "server/pipeline/reference_tracker.h"
#include "server/store/fix_record.h"

namespace uwbfuse::pipeline {

struct FixSinks {
  std::function<void(server::FixRecord&&)> store;  // may block (storage backpressure)
  std::function<void(const server::FixRecord&)> publish;  // never blocks
  // Sees every fix after it was published, before it is stored (the zone detector); may block
  // like the store.
  std::function<void(const server::FixRecord&)> observe;
  // Provisional fixes (provisional set): a range epoch fixed on arrival, while it still waits for
  // older measurements; the time-ordered fix for the same t follows through the sinks above.
  // Never blocks; unset: none are made.
  std::function<void(const server::FixRecord&)> preview;
};

class FixFanout {
 public:
  // `run`: where each fix goes, read per fix (a run started over REST takes the next one).
  FixFanout(const CurrentRun& run, const ReferenceTracker& tracker, FixSinks sinks)
      : run_(run), tracker_(tracker), sinks_(std::move(sinks)) {}

  void operator()(const std::string& tag, const fusion::Fix& fix);
  bool wants_previews() const { return static_cast<bool>(sinks_.preview); }
  void preview(const std::string& tag, const fusion::Fix& fix) const;

 private:
  // The record of `fix` in the current run, stamped now, with its reference point and error.
  server::FixRecord record_of(const std::string& tag, const fusion::Fix& fix) const;

  const CurrentRun& run_;
  const ReferenceTracker& tracker_;
  FixSinks sinks_;
};

// The FixRecord for a fix (covariance terms and quality copied), stamped with the given wall-clock time.
server::FixRecord make_fix_record(std::int64_t run_id, const std::string& tag, const fusion::Fix& fix,
                                  std::int64_t ts_ms = 0);

}  // namespace uwbfuse::pipeline
