#include "server/api/storage_health.h"

#include "server/os/wall_clock.h"
#include <chrono>

namespace uwbfuse::server::api {
namespace {

using nlohmann::json;

json table_json(const store::TableRetention& t) {
  return {{"max_age_days", t.max_age_days > 0 ? json(t.max_age_days) : json(nullptr)},
          {"max_rows", t.max_rows > 0 ? json(t.max_rows) : json(nullptr)}};
}

json epoch_or_null(std::int64_t ts) { return ts > 0 ? json(ts) : json(nullptr); }

}  // namespace

bool storage_degrades_health(const store::StoreCounters& c) {
  return c.state == "error" || c.state == "full" || c.state == "gone" || c.state == "unreachable" ||
         c.pending_run_writes > 0;
}

std::string storage_degraded_reason(const store::StoreCounters& c) {
  if (c.state == "full") return "storage full: " + c.alarm;
  if (c.state == "gone") return "storage gone: " + c.alarm;
  if (c.state == "unreachable") return "storage unreachable: " + c.alarm;
  if (c.state == "error") return "storage error: " + c.last_error + " (rows of a failed batch are dropped and counted)";
  return "storage: the run's start or end could not be written (" + c.last_error +
         "); it is kept in memory and written as soon as a write succeeds: free disk space";
}

json storage_health(const store::Store& store, const store::StoreCounters& c) {
  const std::int64_t now_ms = server::os::wall_clock_ms();
  const auto& r = c.retention_counters;
  json retention = {{"enabled", c.retention.enabled()},
                    {"fixes", table_json(c.retention.fixes)},
                    {"measurements", table_json(c.retention.measurements)},
                    {"catching_up", r.catching_up},
                    {"last_step_ts", epoch_or_null(r.last_step_ts)},
                    {"last_step_ms", r.last_step_ms},
                    {"last_error", r.last_error.empty() ? json(nullptr) : json(r.last_error)}};
  return {{"engine", c.engine},
          {"path", store.path()},
          {"schema_version", store.schema_version()},
          {"last_batch_ms", c.last_batch_ms},
          {"last_commit_ts", epoch_or_null(c.last_commit_ts)},
          {"last_commit_age_s", c.last_commit_ts > 0 ? json(static_cast<double>(now_ms - c.last_commit_ts) / 1000.0)
                                                     : json(nullptr)},
          {"state", c.state},
          {"alarm", c.alarm.empty() ? json(nullptr) : json(c.alarm)},
          {"last_error", c.last_error.empty() ? json(nullptr) : json(c.last_error)},
          {"retention", retention}};
}

}  // namespace uwbfuse::server::api
