#pragma once
// The PostgreSQL store (serve --db postgresql://...): the same tables as the SQLite store
// (migrations/postgresql/), the same reads, and the same write path: a bounded queue, one writer
// thread, batches (COPY for fixes and measurements) committed in one transaction each.
//
// Several instances may share one database: ids come from identity columns, the migrations take
// an advisory lock, and every read sees every instance's rows.
//
// The database going away is not a full disk: nothing is lost that can be kept. The writer holds
// the batch that failed and retries it every full_retry_ms (state "unreachable", an alarm in
// /health) until it commits; meanwhile submit() keeps queueing, and only when the queue is full
// are new rows dropped, counted in dropped_rows and dropped_while_unreachable (a submit never
// blocks on a database that is down). A batch that fails for another reason is retried once,
// then dropped and counted, as in the SQLite store. Reads and synchronous writes reconnect on
// their next call.
#include <memory>
#include <mutex>
#include <thread>
#include <utility>

#include "server/store/postgres/pg_conn.h"
#include "server/store/queued_row.h"
#include "server/store/write_queue.h"
#include "server/store/store.h"

namespace uwbfuse::server::store {

class PgStore final : public Store {
 public:
  // options.path: a libpq connection URI. Connects, applies migrations/postgresql/ and starts the
  // writer. Throws std::runtime_error saying what went wrong and what to do.
  explicit PgStore(StoreOptions options);
  ~PgStore() override;

  const std::string& path() const override { return shown_; }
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
  void commit_batch(const std::vector<Item>& batch,
                    const std::vector<std::pair<StatsKey, fusion::stats::ErrorSummary>>& stats, std::int64_t updated);
  void set_unreachable(const std::string& error);
  void prune_if_due(Clock::time_point& next_prune);
  void refresh_db_bytes(Clock::time_point& next);
  // Runs `fn` on the read connection under read_mu_, reconnecting first when it was lost, and
  // once more after a lost connection.
  template <class Fn>
  auto with_read(Fn&& fn) -> decltype(fn(std::declval<pg::Conn&>()));

  StoreOptions opt_;
  std::string shown_;               // the URI without its password
  int schema_version_ = 0;
  std::unique_ptr<pg::Conn> writer_db_;  // the writer thread's, after construction
  std::unique_ptr<pg::Conn> read_db_;    // reads and synchronous writes, under read_mu_
  std::mutex read_mu_;
  StatsBook stats_book_;            // writer thread only
  std::shared_ptr<std::atomic<int>> open_exports_ = std::make_shared<std::atomic<int>>(0);

  WriteQueue queue_;
  mutable std::mutex mu_;           // counters_
  std::atomic<bool> closing_{false};
  // The writer is retrying a batch the database refused; set and cleared by the writer (under mu_,
  // with the counters), read by submits deciding to drop.
  std::atomic<bool> unreachable_{false};
  StoreCounters counters_;
  LatencyHistogram batch_seconds_;  // under mu_
  std::thread writer_;
};

template <class Fn>
auto PgStore::with_read(Fn&& fn) -> decltype(fn(std::declval<pg::Conn&>())) {
  std::lock_guard lk(read_mu_);
  for (int attempt = 0;; ++attempt) {
    try {
      if (!read_db_->ok()) read_db_->reconnect();
      return fn(*read_db_);
    } catch (const pg::PgError& e) {
      if (!e.connection_lost()) throw;
      if (attempt > 0)
        throw StoreUnavailable(std::string("the database is unreachable: ") + e.what() +
                               "; the request can be repeated once PostgreSQL is back");
    }
  }
}

}  // namespace uwbfuse::server::store
