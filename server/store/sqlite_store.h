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
#include <thread>
#include <variant>

#include "server/store/fix_csv_cursor.h"
#include "server/store/fix_select.h"
#include "server/store/queued_row.h"
#include "server/store/write_queue.h"
#include "server/store/sqlite_db.h"
#include "server/store/store.h"

namespace uwbfuse::server::store {

class SqliteStore final : public Store {
 public:
  // Opens or creates the database. Throws std::runtime_error saying what went wrong and what to do.
  explicit SqliteStore(StoreOptions options);
  ~SqliteStore() override;

  const std::string& path() const override { return opt_.path; }
  int schema_version() const override { return schema_version_; }
  std::int64_t begin_run(const std::string& name, std::int64_t started_ts_ms, const std::string& config_json) override;
  void end_run(std::int64_t run_id, std::int64_t stopped_ts_ms) override;
  std::optional<std::int64_t> put_anchors(const std::vector<drivers::AnchorPosition>& anchors,
                                          const std::string& reason = "replaced", std::int64_t ts_ms = 0) override;
  std::vector<std::int64_t> put_reference_points(const std::vector<ReferencePoint>& points) override;
  StoredReferencePoint add_reference_point(const ReferencePoint& point) override;
  bool update_reference_point(std::int64_t id, const ReferencePoint& point) override;
  bool delete_reference_point(std::int64_t id) override;
  bool stop_run(std::int64_t run_id, std::int64_t stopped_ts_ms) override;
  ArrivalRecord add_arrival(std::int64_t run, const std::string& tag, std::int64_t ref_point,
                            std::optional<double> t, std::int64_t ts_ms) override;
  std::int64_t add_token(const std::string& name, const std::string& role, const std::string& hash_hex,
                         std::int64_t created_ts_ms) override;
  bool revoke_token(std::int64_t id) override;
  void touch_token(std::int64_t id, std::int64_t used_ts_ms) override;
  void put_antenna_delays(const std::vector<AntennaDelayRecord>& delays) override;
  void put_zones(const zones::ZoneSet& set) override;
  void put_floorplan(const FloorplanImage& image) override;
  void put_floorplan_placement(const FloorplanPlacement& placement) override;
  void flush() override;
  void close() override;
  StoreCounters counters() const override;
  void set_max_db_bytes(std::uint64_t bytes) override;
  FixPage fixes_page(const FixFilter& filter, std::optional<FixKey> after, int limit) override;
  std::unique_ptr<FixCsvExport> open_fixes_csv(const FixFilter& filter, std::optional<FixKey> after = std::nullopt,
                                              int rows_per_chunk = 1000) override;
  std::vector<StoredFix> last_fixes() override;
  std::vector<drivers::AnchorPosition> anchors() override;
  std::vector<AnchorVersion> anchor_versions() override;
  std::optional<AnchorVersion> anchor_version(std::int64_t id) override;
  std::vector<StoredReferencePoint> reference_points() override;
  std::vector<RunInfo> runs(int max_runs = 1000) override;
  std::optional<RunInfo> run(std::int64_t id) override;
  std::optional<std::int64_t> latest_run() override;
  std::vector<StatRow> stats(std::int64_t run) override;
  std::uint64_t for_each_recording_line(std::int64_t run, const std::function<void(std::string_view)>& out) override;
  std::optional<StoredReferencePoint> reference_point(std::int64_t id) override;
  std::vector<ArrivalRecord> arrivals(std::int64_t run, int max_rows = 1000) override;
  std::vector<TokenRecord> tokens(bool active_only = false, int max_rows = 10000) override;
  std::optional<TokenRecord> token_by_hash(const std::string& hash_hex) override;
  std::vector<AntennaDelayRecord> antenna_delays() override;
  zones::ZoneSet zones() override;
  ZoneEventPage zone_events_page(const ZoneEventFilter& filter, std::optional<FixKey> after, int limit) override;
  std::optional<FloorplanImage> floorplan() override;
  std::optional<FloorplanInfo> floorplan_info() override;
  FloorplanPlacement floorplan_placement() override;

 private:
  using Item = QueuedRow;

  void enqueue(Item item) override;
  void reject(const std::string& why) override;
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

  WriteQueue queue_;
  mutable std::mutex mu_;           // counters_ and what is marked "under mu_"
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
