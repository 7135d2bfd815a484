#pragma once
// What the server stores and reads back (runs, fixes, measurements, statistics, the site's
// anchors, points, zones and floor plan, API tokens), behind one interface with two engines:
// SqliteStore (sqlite_store.h, the embedded default: one file) and PgStore
// (postgres/pg_store.h: a PostgreSQL database that several instances may share). open_store()
// picks one from --db. Both queue fixes and measurements for one writer thread that commits them
// in batches, and count what they could not store (StoreCounters).
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "drivers/measurement.h"
#include "fusion/stats/error_stats.h"
#include "server/store/fix_csv_export.h"
#include "server/store/fix_quality.h"
#include "server/store/fix_record.h"
#include "server/store/fix_filter.h"
#include "server/store/latency_histogram.h"
#include "server/store/queued_row.h"
#include "server/store/retention.h"
#include "server/store/stats_book.h"
#include "server/zones/zone.h"
#include "server/zones/zone_tracker.h"

namespace uwbfuse::server::store {

// A read or synchronous write that the database could not answer because it is unreachable (a
// PostgreSQL server down or cut off): the REST API answers 503, and the call may be repeated later.
class StoreUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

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
  std::string engine = "sqlite";         // "sqlite" | "postgresql"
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
  std::string state = "ok";              // "ok" | "error" | "full" | "gone" | "unreachable" | "closed"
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
  // PostgreSQL only: the database unreachable (state "unreachable"): the writer holds its batch and
  // retries it; rows that found the queue full meanwhile are dropped and counted here (and in
  // dropped_rows). unreachable_events counts the outages.
  std::uint64_t unreachable_events = 0;
  std::uint64_t dropped_while_unreachable = 0;
  std::int64_t last_commit_ts = 0;       // epoch ms of the last committed batch, 0 = none yet
  std::uint64_t db_bytes = 0;            // size of the database file (PostgreSQL: the database), bytes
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
  virtual ~Store() = default;
  Store() = default;
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  // Where the data is, for messages and /health: the SQLite file's path, or the PostgreSQL URI
  // without its password.
  virtual const std::string& path() const = 0;
  virtual int schema_version() const = 0;

  // Synchronous writes.
  // On a full disk (or an I/O error) the run is not refused: it gets the next free id, is held in
  // memory (pending_run_writes) and stored with the first batch that commits, or at close().
  // Until then GET /api/v1/runs does not list it.
  virtual std::int64_t begin_run(const std::string& name, std::int64_t started_ts_ms, const std::string& config_json) = 0;
  // Never throws for a full disk or an I/O error: the end is held and written later, as above.
  virtual void end_run(std::int64_t run_id, std::int64_t stopped_ts_ms) = 0;
  // Replaces the anchor set (store_anchors.cpp). When the stored set differs and is not empty, it
  // is first kept as a version (`reason`: what replaced it; `ts_ms`: when, epoch ms); the newest
  // kMaxAnchorVersions versions are kept. Returns the kept version's id, if one was kept.
  virtual std::optional<std::int64_t> put_anchors(const std::vector<drivers::AnchorPosition>& anchors,
                                          const std::string& reason = "replaced", std::int64_t ts_ms = 0) = 0;
  virtual std::vector<std::int64_t> put_reference_points(const std::vector<ReferencePoint>& points) = 0;  // ids 1..N
  // One reference point at a time (store_admin.cpp). A new point gets id max+1 and goes last in
  // path order; update keeps id and order. update/delete return false when the id does not exist.
  virtual StoredReferencePoint add_reference_point(const ReferencePoint& point) = 0;
  virtual bool update_reference_point(std::int64_t id, const ReferencePoint& point) = 0;
  virtual bool delete_reference_point(std::int64_t id) = 0;
  // Sets stopped_ts if the run is still going; false if it does not exist or was already stopped.
  virtual bool stop_run(std::int64_t run_id, std::int64_t stopped_ts_ms) = 0;
  virtual ArrivalRecord add_arrival(std::int64_t run, const std::string& tag, std::int64_t ref_point,
                            std::optional<double> t, std::int64_t ts_ms) = 0;
  // API tokens (docs/security.md). `hash_hex` is the SHA-256 of the token; role "read" | "admin".
  virtual std::int64_t add_token(const std::string& name, const std::string& role, const std::string& hash_hex,
                         std::int64_t created_ts_ms) = 0;
  virtual bool revoke_token(std::int64_t id) = 0;  // false if no such token or already revoked
  virtual void touch_token(std::int64_t id, std::int64_t used_ts_ms) = 0;
  // Antenna delays (store_admin.cpp): each record replaces its device's row, in one transaction;
  // the other devices keep theirs.
  virtual void put_antenna_delays(const std::vector<AntennaDelayRecord>& delays) = 0;
  // Replaces the zone set and its options in one transaction (store_zones.cpp; validated by the caller).
  virtual void put_zones(const zones::ZoneSet& set) = 0;
  // The floor plan (store_floorplan.cpp): the image replaces the stored one; the placement is
  // kept apart and survives a new image.
  virtual void put_floorplan(const FloorplanImage& image) = 0;
  virtual void put_floorplan_placement(const FloorplanPlacement& placement) = 0;

  // Asynchronous writes, queued for the writer thread (each engine's header says what a full queue
  // does). Thread-safe. A row that cannot be stored (a non-finite t, a measurement line over
  // 64 KiB) is not queued: it is counted in rejected_rows and errors, with last_error saying why.
  void submit(FixRecord fix);
  void submit_measurement(std::int64_t run, double t, std::string kind, std::string tag, std::string line);
  // A zone enter/exit event, queued and committed like a fix.
  void submit_zone_event(zones::ZoneEvent event);
  // Returns when everything submitted before the call is committed (or dropped after a failure).
  virtual void flush() = 0;
  // flush() and stop the writer. Later submits are dropped and counted. Idempotent.
  virtual void close() = 0;
  virtual StoreCounters counters() const = 0;
  // Changes the max_db_bytes quota (0 = none); the writer applies it before its next batch.
  virtual void set_max_db_bytes(std::uint64_t bytes) = 0;

  // Reads. Thread-safe.
  virtual FixPage fixes_page(const FixFilter& filter, std::optional<FixKey> after, int limit) = 0;
  // A CSV cursor for the selection, or nullptr when max_csv_exports are already open.
  virtual std::unique_ptr<FixCsvExport> open_fixes_csv(const FixFilter& filter, std::optional<FixKey> after = std::nullopt,
                                              int rows_per_chunk = 1000) = 0;
  virtual std::vector<StoredFix> last_fixes() = 0;  // newest per (tag, source), by tag
  virtual std::vector<drivers::AnchorPosition> anchors() = 0;  // insertion order
  virtual std::vector<AnchorVersion> anchor_versions() = 0;  // newest first, at most kMaxAnchorVersions
  virtual std::optional<AnchorVersion> anchor_version(std::int64_t id) = 0;
  virtual std::vector<StoredReferencePoint> reference_points() = 0;  // path order
  virtual std::vector<RunInfo> runs(int max_runs = 1000) = 0;  // the newest max_runs, oldest first
  virtual std::optional<RunInfo> run(std::int64_t id) = 0;
  virtual std::optional<std::int64_t> latest_run() = 0;
  virtual std::vector<StatRow> stats(std::int64_t run) = 0;
  // The run's raw measurements as recording lines (docs/recording-format.md), in the order they
  // were received, one call per stored row (a row may hold several lines). Returns the row count.
  // Holds the read connection for the whole export: meant for the offline `export-recording`.
  virtual std::uint64_t for_each_recording_line(std::int64_t run, const std::function<void(std::string_view)>& out) = 0;
  virtual std::optional<StoredReferencePoint> reference_point(std::int64_t id) = 0;
  virtual std::vector<ArrivalRecord> arrivals(std::int64_t run, int max_rows = 1000) = 0;  // the newest max_rows, oldest first
  virtual std::vector<TokenRecord> tokens(bool active_only = false, int max_rows = 10000) = 0;  // by id
  // The token with this hash, revoked or not: one row through the UNIQUE index on api_tokens.hash.
  virtual std::optional<TokenRecord> token_by_hash(const std::string& hash_hex) = 0;
  virtual std::vector<AntennaDelayRecord> antenna_delays() = 0;  // by kind, id
  virtual zones::ZoneSet zones() = 0;  // in their stored order; dwell_s default when none set
  // Zone events oldest first in (ts, id) order, at most `limit`, strictly after `after`.
  virtual ZoneEventPage zone_events_page(const ZoneEventFilter& filter, std::optional<FixKey> after, int limit) = 0;
  virtual std::optional<FloorplanImage> floorplan() = 0;
  // The stored image's type, size and sha256 without reading its bytes.
  virtual std::optional<FloorplanInfo> floorplan_info() = 0;
  virtual FloorplanPlacement floorplan_placement() = 0;

 protected:
  // A row that passed submit's checks, for the writer's queue.
  virtual void enqueue(QueuedRow row) = 0;
  // A row submit refused: counted, `why` becomes last_error.
  virtual void reject(const std::string& why) = 0;
};

// The store --db names: a postgresql:// (or postgres://) URI opens PgStore, anything else is the
// SQLite file's path. Throws std::runtime_error saying what went wrong and what to do.
std::unique_ptr<Store> open_store(StoreOptions options);

}  // namespace uwbfuse::server::store
