#pragma once
// What the REST handlers of /api/v1/runs and /api/v1/stats ask of the run owner
// (server/pipeline/run_controller.h implements it over the store and the running pipeline; the
// api library does not link the pipeline). The handlers own the HTTP side: roles, bodies, errors.
// All calls from request threads.
#include <cstdint>
#include <optional>
#include <string>

#include "server/store/store.h"

namespace uwbfuse::server::api {

class RunControl {
 public:
  virtual ~RunControl() = default;
  // The run this server writes its fixes and measurements to; 0 before the first has begun.
  virtual std::int64_t current_run() = 0;
  // Stops the current run (if still going) and begins `name` at the same instant; fixes and
  // measurements go to it from the next one on. Returns the new run as stored.
  virtual store::RunInfo start_run(const std::string& name, const std::string& config_json) = 0;
  // Sets `id`'s stopped_ts (that run's only): the run as stored, or nullopt when it does not
  // exist or was stopped already.
  virtual std::optional<store::RunInfo> stop_run(std::int64_t id) = 0;
  // An arrival just stored: the pipeline scores the tag's next fixes of that run against the point.
  virtual void arrival(const store::ArrivalRecord& a) = 0;
};

}  // namespace uwbfuse::server::api
