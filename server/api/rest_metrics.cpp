// GET /metrics (Prometheus text 0.0.4): the store's and the API's own metrics, then whatever the
// registered providers (pipeline, http) add. GET /api/v1/openapi.json: the embedded document.
#include "server/api/rest_api.h"
#include "server/api/rest_util.h"

namespace uwbfuse::server::api {
namespace {

void store_metrics(MetricsText& m, const store::StoreCounters& c) {
  m.counter("uwbfuse_store_fixes_written_total", "Fixes committed to SQLite.", static_cast<double>(c.written_fixes));
  m.counter("uwbfuse_store_measurements_written_total", "Measurements committed to SQLite.",
            static_cast<double>(c.written_measurements));
  m.counter("uwbfuse_store_batches_total", "Write transactions committed.", static_cast<double>(c.batches));
  m.counter("uwbfuse_store_blocked_submits_total", "Submits that waited for space in the full write queue.",
            static_cast<double>(c.blocked_submits));
  m.counter("uwbfuse_store_errors_total", "Failed batch attempts and refused rows.", static_cast<double>(c.errors));
  m.counter("uwbfuse_store_dropped_rows_total", "Rows lost because SQLite failed their batch twice.",
            static_cast<double>(c.dropped_rows));
  m.counter("uwbfuse_store_rejected_rows_total", "Rows refused at submit (non-finite t, line over 64 KiB, after close).",
            static_cast<double>(c.rejected_rows));
  m.gauge("uwbfuse_store_queue_depth", "Rows waiting for the writer thread.", static_cast<double>(c.queue_depth));
  m.gauge("uwbfuse_store_queue_capacity", "Capacity of the write queue, rows.", static_cast<double>(c.queue_capacity));
  m.counter("uwbfuse_store_full_events_total", "Times writing stopped because SQLite reported the disk full or an I/O error.",
            static_cast<double>(c.full_events));
  m.counter("uwbfuse_store_dropped_while_full_rows_total", "Rows dropped while writing was stopped (disk full, I/O error).",
            static_cast<double>(c.dropped_while_full));
  m.gauge("uwbfuse_store_alarm", "1 while writing is stopped: a full disk, an I/O error, the file deleted (see /api/v1/health).",
          c.alarm.empty() ? 0 : 1);
  m.gauge("uwbfuse_store_db_bytes", "Size of the SQLite database file, bytes.", static_cast<double>(c.db_bytes));
  m.gauge("uwbfuse_store_wal_bytes", "Size of the SQLite write-ahead log, bytes.", static_cast<double>(c.wal_bytes));
  m.counter("uwbfuse_store_pruned_rows_total", "Rows deleted by retention.",
            static_cast<double>(c.retention_counters.pruned_fixes), {{"table", "fixes"}});
  m.counter("uwbfuse_store_pruned_rows_total", "", static_cast<double>(c.retention_counters.pruned_measurements),
            {{"table", "measurements"}});
  for (const char* state : {"ok", "error", "full", "gone", "unreachable", "closed"})
    m.gauge("uwbfuse_store_state", "1 for the store's current state, 0 for the others.", c.state == state ? 1 : 0,
            {{"state", state}});
  m.counter("uwbfuse_store_unreachable_total", "Times the database (PostgreSQL) became unreachable.",
            static_cast<double>(c.unreachable_events));
  m.counter("uwbfuse_store_dropped_while_unreachable_total",
            "Rows dropped because the queue was full while the database was unreachable.",
            static_cast<double>(c.dropped_while_unreachable));
  m.histogram("uwbfuse_store_batch_seconds", "Time to write and commit one batch, seconds.", c.batch_seconds);
}

// Every source and quality, zeros included, so a rate() over any of them exists from the first
// scrape (a series that appears only with its first degraded fix hides the step from 0).
void fix_quality_metrics(MetricsText& m, const store::StoreCounters& c) {
  for (const auto source : {fusion::FixSource::Uwb, fusion::FixSource::Fused})
    for (const auto quality : store::kFixQualities)
      m.counter("uwbfuse_fixes_total",
                "Fixes made, by source and quality (ok, degraded: covariance over the bound or degenerate "
                "anchor geometry, reinit: the filter was just initialised), counted when handed to the store.",
                static_cast<double>(c.accepted_fixes[source == fusion::FixSource::Uwb ? 0 : 1]
                                                    [store::fix_quality_index(quality)]),
                {{"source", fusion::to_string(source)}, {"quality", fusion::to_string(quality)}});
}

}  // namespace

HttpResponse RestApi::openapi(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  HttpResponse r;
  r.body = std::string(openapi_document());
  return r;
}

HttpResponse RestApi::metrics(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  MetricsText m;
  const store::StoreCounters counters = store_.counters();
  store_metrics(m, counters);
  fix_quality_metrics(m, counters);
  static constexpr const char* kClasses[] = {"", "1xx", "2xx", "3xx", "4xx", "5xx"};
  for (int i = 1; i <= 5; ++i)
    m.counter("uwbfuse_api_responses_total", "REST answers by status class.",
              static_cast<double>(responses_[i].load(std::memory_order_relaxed)), {{"code", kClasses[i]}});
  m.counter("uwbfuse_api_auth_refused_total", "Requests refused for a missing or invalid token (401) or a role too low (403).",
            static_cast<double>(unauthorized_.load(std::memory_order_relaxed)), {{"status", "401"}});
  m.counter("uwbfuse_api_auth_refused_total", "", static_cast<double>(forbidden_.load(std::memory_order_relaxed)),
            {{"status", "403"}});
  for (const auto& p : metrics_providers_) p(m);
  HttpResponse r;
  r.content_type = kMetricsContentType;
  r.body = m.str();
  return r;
}

}  // namespace uwbfuse::server::api
