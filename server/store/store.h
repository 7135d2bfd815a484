#pragma once
// The SQLite store: one file, WAL, migrations applied on open.
//
// Writes of fixes and measurements are asynchronous: submit() puts a row on a bounded queue and one
// writer thread commits them in batches (up to batch_max_rows rows, or what has arrived within
// batch_max_ms of the first row). When the queue is full, submit() BLOCKS until the writer has made
// room — backpressure, so nothing is ever dropped for lack of space; each such wait is counted in
// blocked_submits. Rows are lost only if SQLite itself fails a batch (disk full, I/O error): the
// batch is retried once, then dropped and counted (dropped_rows, errors, state "error").
// When SQLite reports the disk (or the max_db_bytes quota) full, or an I/O error, the writer stops
// writing: it keeps taking rows off the queue (so producers never block) and drops them, counted,
// while it tries one batch every full_retry_ms; the first batch that commits ends the alarm.
// Retention (retention.h) is pruned by the writer thread between batches.
// Run, anchor and reference-point writes are synchronous. Reads use their own connection,
// serialized by a mutex, and are safe from any thread.
#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include "drivers/measurement.h"
#include "fusion/stats/error_stats.h"
#include "server/store/fix_csv_cursor.h"
#include "server/store/fix_quality.h"
#include "server/store/fix_record.h"
#include "server/store/fix_select.h"
#include "server/store/latency_histogram.h"
#include "server/store/retention.h"
#include "server/store/sqlite_db.h"
#include "server/store/stats_book.h"
#include "server/zones/zone.h"
#include "server/zones/zone_tracker.h"

namespace uwbfuse::server::store {

struct StoreOptions {
  std::string path;                      // the database file; parent folders are created
  std::string migrations_dir;            // empty: default_migrations_dir()
  std::size_t queue_capacity = 65536;    // rows (fixes + measurements) waiting for the writer
  int batch_max_rows = 2000;
  int batch_max_ms = 100;
  StatsBookOptions stats;
  // Summarising a key sorts up to max_samples_per_key errors. While the writer keeps up (queue
  // empty after a batch), or on flush()/close(), every batch refreshes the stats; when rows back up,
  // at most one refresh per stats_refresh_ms, so statistics never slow the writer down much.
  int stats_refresh_ms = 1000;
  int max_csv_exports = 8;               // concurrent CSV cursors (each holds a connection)
  int busy_timeout_ms = 5000;
  RetentionOptions retention;            // default: keep everything
  // A quota on the database file (PRAGMA max_page_count), bytes; 0 = only the disk limits it.
  // Reaching it is handled exactly like a full disk.
  std::uint64_t max_db_bytes = 0;
  int full_retry_ms = 1000;              // while full: how often one batch is tried again
};

// Fixes accepted onto the write queue, by source ([0] uwb, [1] fused) and quality
// (fix_quality_index): every fix the pipeline made, also those a failed batch or a full disk
// later drops (they reached the WebSocket clients all the same); /metrics `uwbfuse_fixes_total`.
using FixCountsByQuality = std::array<std::array<std::uint64_t, kFixQualityCount>, 2>;

struct StoreCounters {
  std::size_t queue_depth = 0;
  std::size_t queue_capacity = 0;
  std::uint64_t written_fixes = 0;
  std::uint64_t written_measurements = 0;
  std::uint64_t written_zone_events = 0;
  std::uint64_t batches = 0;
  std::uint64_t blocked_submits = 0;     // submits that had to wait for queue space
  double last_batch_ms = 0;              // wall time of the last commit, milliseconds
  std::uint64_t errors = 0;              // failed batch attempts and rejected submits
  std::uint64_t dropped_rows = 0;        // rows lost because SQLite failed their batch twice
  std::uint64_t rejected_rows = 0;       // refused at submit: non-finite t, line > 64 KiB, after close()
  FixCountsByQuality accepted_fixes{};   // [source][quality], counted at submit (above)
  std::string state = "ok";              // "ok" | "error" | "full" | "gone" | "closed"
  std::string last_error;
  std::string alarm;                     // set while state is "full": what happened, what to do
  std::uint64_t full_events = 0;         // times writing stopped for a full disk or an I/O error
  std::uint64_t dropped_while_full = 0;  // rows dropped (also in dropped_rows) while writing was stopped
  // A run's start or end that a full disk (or I/O error) kept from the database: held in memory
  // and written with the first batch that commits, or at close(). 0..2 now (one run per process).
  std::uint64_t pending_run_writes = 0;
  // The database file deleted or replaced under the server (its inode checked every second):
  // state "gone", writing stops (rows dropped and counted here and in dropped_rows), and the rows
  // written before, still counted in written_*, are in the deleted file.
  std::uint64_t dropped_while_gone = 0;
  std::int64_t last_commit_ts = 0;       // epoch ms of the last committed batch, 0 = none yet
  std::uint64_t db_bytes = 0;            // size of the database file, bytes
  std::uint64_t wal_bytes = 0;           // size of the -wal file, bytes
  RetentionOptions retention;            // as configured
  RetentionCounters retention_counters;
  HistogramSnapshot batch_seconds;       // commit time of each successful batch, seconds
};

struct ReferencePoint {
  std::string name;
  fusion::Vec3 p = fusion::Vec3::Zero();  // metres
};

struct StoredReferencePoint {
  std::int64_t id = 0;
  ReferencePoint point;
};

struct RunInfo {
  std::int64_t id = 0;
  std::string name;
  std::int64_t started_ts = 0;                // epoch ms
  std::optional<std::int64_t> stopped_ts;     // epoch ms
  std::string config;                         // JSON text
};

// "Tag `tag` arrived at reference point `ref_point`" (POST /api/v1/runs/{id}/arrivals).
struct ArrivalRecord {
  std::int64_t id = 0;
  std::int64_t run = 0;
  std::string tag;
  std::int64_t ref_point = 0;
  std::optional<double> t;                    // seconds on the run's clock; empty = "now"
  std::int64_t ts = 0;                        // epoch ms, when recorded
};

// An API token as stored: only the SHA-256 of the token (hex), never the token.
struct TokenRecord {
  std::int64_t id = 0;
  std::string name;
  std::string role;                           // "read" | "admin"
  std::string hash;                           // 64 lowercase hex digits
  std::int64_t created_ts = 0;                // epoch ms
  std::optional<std::int64_t> last_used_ts;   // epoch ms
  bool revoked = false;
};

// A replaced anchor layout (migration 005), kept so that it can be restored.
struct AnchorVersion {
  std::int64_t id = 0;                        // the version number, increasing
  std::int64_t ts = 0;                        // epoch ms, when it was replaced
  std::string reason;                         // what replaced it: "PUT /api/v1/anchors", "survey apply", ...
  std::vector<drivers::AnchorPosition> anchors;  // metres, in their insertion order
};
inline constexpr int kMaxAnchorVersions = 100;
// One device's antenna delay as stored (migration 006).
struct AntennaDelayRecord {
  std::string kind;             // "anchor" | "tag"
  std::string id;
  double delta_m = 0.0;         // m
  double sigma_m = 0.0;         // m, 1-sigma
  std::string source;           // how it was obtained
  std::int64_t updated_ts = 0;  // epoch ms
};

// The floor plan image (migration 007): the bytes as uploaded and their checked media type.
struct FloorplanImage {
  std::string media_type;       // "image/png" | "image/jpeg" | "image/svg+xml"
  std::string bytes;
  std::string sha256;           // hex digest of bytes
  std::int64_t updated_ts = 0;  // epoch ms
};
// The stored image without its bytes: what a revalidating GET and the placement need.
struct FloorplanInfo {
  std::string media_type;
  std::int64_t bytes = 0;       // its size
  std::string sha256;
  std::int64_t updated_ts = 0;  // epoch ms
};
// Where the floor plan lies in the anchors' frame (migration 007): a plan point of image pixel
// (u, v) (v down) is origin + metres_per_pixel * R(rotation_deg) * (u, -v).
struct FloorplanPlacement {
  double origin_x = 0.0, origin_y = 0.0;  // m, the image's top-left corner
  double metres_per_pixel = 0.01;         // m/px, > 0
  double rotation_deg = 0.0;              // degrees, counter-clockwise
  std::optional<std::int64_t> updated_ts; // epoch ms; empty: never set (these defaults)
};

struct StatRow {
  std::int64_t ref_point = 0;                 // 0 = overall
  fusion::FixSource source = fusion::FixSource::Uwb;
  fusion::stats::ErrorSummary summary;        // metres
  std::int64_t updated_ts = 0;                // epoch ms
};

// An enter/exit event as stored (migration 007), id in (ts, id) order like fixes.
struct StoredZoneEvent {
  std::int64_t id = 0;
  zones::ZoneEvent event;
  FixKey key() const { return {event.ts, id}; }
};

struct ZoneEventFilter {
  std::optional<std::string> tag;
  std::optional<std::string> zone;
  std::optional<std::int64_t> from_ts;   // inclusive, epoch ms
  std::optional<std::int64_t> to_ts;     // inclusive, epoch ms
};

struct ZoneEventPage {
  std::vector<StoredZoneEvent> events;
  std::optional<FixKey> next;            // set when more rows follow
};

struct FixPage {
  std::vector<StoredFix> fixes;
  std::optional<FixKey> next;                 // set when more rows follow
};

class Store {
 public:
  using Clock = std::chrono::steady_clock;
  // Opens or creates the database. Throws std::runtime_error saying what went wrong and what to do.
  explicit Store(StoreOptions options);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  const std::string& path() const { return opt_.path; }
  int schema_version() const { return schema_version_; }

  // Synchronous writes.
  // On a full disk (or an I/O error) the run is not refused: it gets the next free id, is held in
  // memory (pending_run_writes) and stored with the first batch that commits, or at close().
  // Until then GET /api/v1/runs does not list it.
  std::int64_t begin_run(const std::string& name, std::int64_t started_ts_ms, const std::string& config_json);
  // Never throws for a full disk or an I/O error: the end is held and written later, as above.
  void end_run(std::int64_t run_id, std::int64_t stopped_ts_ms);
  // Replaces the anchor set (store_anchors.cpp). When the stored set differs and is not empty, it
  // is first kept as a version (`reason`: what replaced it; `ts_ms`: when, epoch ms); the newest
  // kMaxAnchorVersions versions are kept. Returns the kept version's id, if one was kept.
  std::optional<std::int64_t> put_anchors(const std::vector<drivers::AnchorPosition>& anchors,
                                          const std::string& reason = "replaced", std::int64_t ts_ms = 0);
  std::vector<std::int64_t> put_reference_points(const std::vector<ReferencePoint>& points);  // ids 1..N
  // One reference point at a time (store_admin.cpp). A new point gets id max+1 and goes last in
  // path order; update keeps id and order. update/delete return false when the id does not exist.
  StoredReferencePoint add_reference_point(const ReferencePoint& point);
  bool update_reference_point(std::int64_t id, const ReferencePoint& point);
  bool delete_reference_point(std::int64_t id);
  // Sets stopped_ts if the run is still going; false if it does not exist or was already stopped.
  bool stop_run(std::int64_t run_id, std::int64_t stopped_ts_ms);
  ArrivalRecord add_arrival(std::int64_t run, const std::string& tag, std::int64_t ref_point,
                            std::optional<double> t, std::int64_t ts_ms);
  // API tokens (docs/security.md). `hash_hex` is the SHA-256 of the token; role "read" | "admin".
  std::int64_t add_token(const std::string& name, const std::string& role, const std::string& hash_hex,
                         std::int64_t created_ts_ms);
  bool revoke_token(std::int64_t id);          // false if no such token or already revoked
  void touch_token(std::int64_t id, std::int64_t used_ts_ms);
  // Antenna delays (store_admin.cpp): each record replaces its device's row, in one transaction;
  // the other devices keep theirs.
  void put_antenna_delays(const std::vector<AntennaDelayRecord>& delays);
  // Replaces the zone set and its options in one transaction (store_zones.cpp; validated by the caller).
  void put_zones(const zones::ZoneSet& set);
  // The floor plan (store_floorplan.cpp): the image replaces the stored one; the placement is
  // kept apart and survives a new image.
  void put_floorplan(const FloorplanImage& image);
  void put_floorplan_placement(const FloorplanPlacement& placement);

  // Asynchronous writes (see the header comment for the backpressure policy). Thread-safe.
  void submit(FixRecord fix);
  void submit_measurement(std::int64_t run, double t, std::string kind, std::string tag, std::string line);
  // A zone enter/exit event (store_zones.cpp), queued and committed like a fix.
  void submit_zone_event(zones::ZoneEvent event);
  // Returns when everything submitted before the call is committed (or dropped after a failure).
  void flush();
  // flush() and stop the writer. Later submits are dropped and counted. Idempotent.
  void close();
  StoreCounters counters() const;
  // Changes the max_db_bytes quota (0 = none); the writer applies it before its next batch.
  void set_max_db_bytes(std::uint64_t bytes);

  // Reads. Thread-safe.
  FixPage fixes_page(const FixFilter& filter, std::optional<FixKey> after, int limit);
  // A CSV cursor for the selection, or nullptr when max_csv_exports are already open.
  std::unique_ptr<FixCsvCursor> open_fixes_csv(const FixFilter& filter, std::optional<FixKey> after = std::nullopt,
                                              int rows_per_chunk = 1000);
  std::vector<StoredFix> last_fixes();                        // newest per (tag, source), by tag
  std::vector<drivers::AnchorPosition> anchors();             // insertion order
  std::vector<AnchorVersion> anchor_versions();               // newest first, at most kMaxAnchorVersions
  std::optional<AnchorVersion> anchor_version(std::int64_t id);
  std::vector<StoredReferencePoint> reference_points();       // path order
  std::vector<RunInfo> runs(int max_runs = 1000);             // the newest max_runs, oldest first
  std::optional<RunInfo> run(std::int64_t id);
  std::optional<std::int64_t> latest_run();
  std::vector<StatRow> stats(std::int64_t run);
  // The run's raw measurements as recording lines (docs/recording-format.md), in the order they
  // were received, one call per stored row (a row may hold several lines). Returns the row count.
  // Holds the read connection for the whole export: meant for the offline `export-recording`.
  std::uint64_t for_each_recording_line(std::int64_t run, const std::function<void(std::string_view)>& out);
  std::optional<StoredReferencePoint> reference_point(std::int64_t id);
  std::vector<ArrivalRecord> arrivals(std::int64_t run, int max_rows = 1000);  // the newest max_rows, oldest first
  std::vector<TokenRecord> tokens(bool active_only = false, int max_rows = 10000);  // by id
  std::vector<AntennaDelayRecord> antenna_delays();           // by kind, id
  zones::ZoneSet zones();                                     // in their stored order; dwell_s default when none set
  // Zone events oldest first in (ts, id) order, at most `limit`, strictly after `after`.
  ZoneEventPage zone_events_page(const ZoneEventFilter& filter, std::optional<FixKey> after, int limit);
  std::optional<FloorplanImage> floorplan();
  // The stored image's type, size and sha256 without reading its bytes.
  std::optional<FloorplanInfo> floorplan_info();
  FloorplanPlacement floorplan_placement();

 private:
  struct MeasurementRow {
    std::int64_t run;
    double t;
    std::int64_t ts;  // epoch ms when submitted
    std::string kind, tag, line;
  };
  using Item = std::variant<FixRecord, MeasurementRow, zones::ZoneEvent>;

  void enqueue(Item item);
  void writer_loop();
  void write_batch(std::vector<Item>& batch, bool refresh_stats);
  void record_error(const std::string& what);
  void prune_if_due(Clock::time_point& next_prune);
  void apply_max_db_bytes();
  // Batch failed with a full disk / I/O error: stop writing and raise the alarm.
  void enter_full(const std::string& error, std::size_t rows);
  // Writer thread, at most once a second: is opt_.path still the file this store opened?
  void check_file();
  // Writes the pending run start/end on `db` (inside the caller's transaction); returns what it
  // wrote, so that only those are cleared after the commit.
  struct PendingRunWrites {
    struct Begin {
      std::int64_t id;
      std::string name;
      std::int64_t started_ts;
      std::string config;
    };
    std::optional<Begin> begin;
    std::optional<std::pair<std::int64_t, std::int64_t>> end;  // run id, stopped_ts
    bool empty() const { return !begin && !end; }
  };
  PendingRunWrites take_pending_runs_for_write();   // a copy, under mu_
  static void write_pending_runs(Db& db, const PendingRunWrites& w);
  void clear_pending_runs(const PendingRunWrites& written);

  StoreOptions opt_;
  int schema_version_ = 0;
  std::unique_ptr<Db> writer_db_;   // used only by the writer thread after construction
  std::unique_ptr<Db> read_db_;     // reads and synchronous writes, under read_mu_
  std::mutex read_mu_;
  StatsBook stats_book_;            // writer thread only
  std::shared_ptr<std::atomic<int>> open_exports_ = std::make_shared<std::atomic<int>>(0);

  mutable std::mutex mu_;
  std::condition_variable not_empty_, not_full_, committed_;
  std::deque<Item> queue_;
  std::uint64_t submitted_ = 0;     // rows accepted onto the queue
  std::uint64_t finished_ = 0;      // rows committed or dropped by the writer
  int flush_waiters_ = 0;
  bool stopping_ = false;
  bool closed_ = false;
  StoreCounters counters_;
  LatencyHistogram batch_seconds_;  // under mu_
  std::unique_ptr<Pruner> pruner_;  // writer thread only; null when retention is off
  std::atomic<std::uint64_t> max_db_bytes_{0};
  std::uint64_t applied_max_db_bytes_ = 0;  // writer thread only
  bool full_ = false;               // writer thread only; counters_.state mirrors it under mu_
  Clock::time_point next_full_probe_{};
  PendingRunWrites pending_runs_;   // under mu_
  std::uint64_t file_dev_ = 0, file_ino_ = 0;  // the database file as opened
  Clock::time_point next_file_check_{};        // writer thread only
  bool gone_ = false;                          // writer thread only; counters_.state mirrors it
  std::thread writer_;
};

}  // namespace uwbfuse::server::store
