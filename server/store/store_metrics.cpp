#include "server/store/store_metrics.h"

namespace uwbfuse::server::store {
namespace {

using obs::counter;
using obs::gauge;

constexpr obs::Metric kFixesWritten = counter("uwbfuse_store_fixes_written_total", "Fixes committed to the database.", "storage/written_fixes");
constexpr obs::Metric kMeasurementsWritten = counter("uwbfuse_store_measurements_written_total", "Measurements committed to the database.", "storage/written_measurements");
constexpr obs::Metric kZoneEventsWritten = counter("uwbfuse_store_zone_events_written_total", "Zone events committed to the database.", "storage/written_zone_events");
constexpr obs::Metric kBatches = counter("uwbfuse_store_batches_total", "Write transactions committed.", "storage/batches");
constexpr obs::Metric kBlocked = counter("uwbfuse_store_blocked_submits_total", "Submits that waited for space in the full write queue.", "storage/blocked_submits");
constexpr obs::Metric kErrors = counter("uwbfuse_store_errors_total", "Failed batch attempts and refused rows.", "storage/errors");
constexpr obs::Metric kDropped = counter("uwbfuse_store_dropped_rows_total", "Rows lost because the database failed their batch twice.", "storage/dropped_rows");
constexpr obs::Metric kRejected = counter("uwbfuse_store_rejected_rows_total", "Rows refused at submit (non-finite t, line over 64 KiB, after close).", "storage/rejected_rows");
constexpr obs::Metric kQueueDepth = gauge("uwbfuse_store_queue_depth", "Rows waiting for the writer thread.", "", "storage/queue_depth");
constexpr obs::Metric kQueueCapacity = gauge("uwbfuse_store_queue_capacity", "Capacity of the write queue, rows.", "", "storage/queue_capacity");
constexpr obs::Metric kFullEvents = counter("uwbfuse_store_full_events_total", "Times writing stopped because the database reported the disk full or an I/O error.", "storage/full_events");
constexpr obs::Metric kDroppedWhileFull = counter("uwbfuse_store_dropped_while_full_rows_total", "Rows dropped while writing was stopped (disk full, I/O error).", "storage/dropped_while_full");
constexpr obs::Metric kDroppedWhileGone = counter("uwbfuse_store_dropped_while_gone_rows_total", "Rows dropped because the database file was deleted or replaced.", "storage/dropped_while_gone");
constexpr obs::Metric kPendingRunWrites = gauge("uwbfuse_store_pending_run_writes", "A run's start or end held in memory because a full disk kept it from the database.", "", "storage/pending_run_writes");
constexpr obs::Metric kAlarm = gauge("uwbfuse_store_alarm", "1 while writing is stopped: a full disk, an I/O error, the file deleted (see /api/v1/health).");
constexpr obs::Metric kDbBytes = gauge("uwbfuse_store_db_bytes", "Size of the database file (PostgreSQL: the database), bytes.", "bytes", "storage/db_bytes");
constexpr obs::Metric kWalBytes = gauge("uwbfuse_store_wal_bytes", "Size of the SQLite write-ahead log, bytes.", "bytes", "storage/wal_bytes");
constexpr obs::Metric kPruned = counter("uwbfuse_store_pruned_rows_total", "Rows deleted by retention.", "storage/retention/pruned_{table}");
constexpr obs::Metric kRetentionSteps = counter("uwbfuse_store_retention_steps_total", "Retention delete transactions run.", "storage/retention/steps");
constexpr obs::Metric kRetentionErrors = counter("uwbfuse_store_retention_errors_total", "Retention steps that failed (retried at the next interval).", "storage/retention/errors");
constexpr obs::Metric kState = gauge("uwbfuse_store_state", "1 for the store's current state, 0 for the others.");
constexpr obs::Metric kUnreachable = counter("uwbfuse_store_unreachable_total", "Times the database (PostgreSQL) became unreachable.", "storage/unreachable_events");
constexpr obs::Metric kDroppedWhileUnreachable = counter("uwbfuse_store_dropped_while_unreachable_total", "Rows dropped because the queue was full while the database was unreachable.", "storage/dropped_while_unreachable");
constexpr obs::Metric kBatchSeconds{obs::Kind::histogram, "uwbfuse_store_batch_seconds", "Time to write and commit one batch, seconds.", "seconds"};
constexpr obs::Metric kFixes = counter("uwbfuse_fixes_total",
    "Fixes made, by source and quality (ok, degraded: covariance over the bound or degenerate anchor geometry, reinit: "
    "the filter was just initialised), counted when handed to the store.");

}  // namespace

void collect_store(const StoreCounters& c, obs::Samples& s) {
  s.add(kFixesWritten, c.written_fixes);
  s.add(kMeasurementsWritten, c.written_measurements);
  s.add(kZoneEventsWritten, c.written_zone_events);
  s.add(kBatches, c.batches);
  s.add(kBlocked, c.blocked_submits);
  s.add(kErrors, c.errors);
  s.add(kDropped, c.dropped_rows);
  s.add(kRejected, c.rejected_rows);
  s.add(kQueueDepth, c.queue_depth);
  s.add(kQueueCapacity, c.queue_capacity);
  s.add(kFullEvents, c.full_events);
  s.add(kDroppedWhileFull, c.dropped_while_full);
  s.add(kDroppedWhileGone, c.dropped_while_gone);
  s.add(kPendingRunWrites, c.pending_run_writes);
  s.add(kAlarm, c.alarm.empty() ? 0 : 1);
  s.add(kDbBytes, c.db_bytes);
  s.add(kWalBytes, c.wal_bytes);
  s.add(kPruned, c.retention_counters.pruned_fixes, {{"table", "fixes"}});
  s.add(kPruned, c.retention_counters.pruned_measurements, {{"table", "measurements"}});
  s.add(kRetentionSteps, c.retention_counters.steps);
  s.add(kRetentionErrors, c.retention_counters.errors);
  for (const char* state : {"ok", "error", "full", "gone", "unreachable", "closed"})
    s.add(kState, c.state == state ? 1 : 0, {{"state", state}});
  s.add(kUnreachable, c.unreachable_events);
  s.add(kDroppedWhileUnreachable, c.dropped_while_unreachable);
  s.add(kBatchSeconds, obs::Histogram{c.batch_seconds.upper_bounds, c.batch_seconds.cumulative, c.batch_seconds.sum,
                                      c.batch_seconds.count});
  // Every source and quality, zeros included, so a rate() over any of them exists from the first
  // scrape (a series that appears only with its first degraded fix hides the step from 0).
  for (const auto source : {fusion::FixSource::Uwb, fusion::FixSource::Fused})
    for (const auto quality : kFixQualities)
      s.add(kFixes, c.accepted_fixes[source == fusion::FixSource::Uwb ? 0 : 1][fix_quality_index(quality)],
            {{"source", fusion::to_string(source)}, {"quality", fusion::to_string(quality)}});
}

}  // namespace uwbfuse::server::store
