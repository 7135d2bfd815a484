#include "server/store/sqlite_store.h"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <set>
#include <stdexcept>

#include "server/os/thread_role.h"
#include "server/os/wall_clock.h"
#include "server/store/migrations.h"

namespace uwbfuse::server::store {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

void configure(Db& db, int busy_timeout_ms) {
  sqlite3_busy_timeout(db.raw(), busy_timeout_ms);
}

std::uint64_t file_bytes(const std::string& path) {
  std::error_code ec;
  const auto n = fs::file_size(path, ec);
  return ec ? 0 : static_cast<std::uint64_t>(n);
}

}  // namespace

SqliteStore::SqliteStore(StoreOptions options)
    : opt_(std::move(options)),
      stats_book_(opt_.stats),
      queue_({opt_.queue_capacity, static_cast<std::size_t>(std::max(opt_.batch_max_rows, 1)), opt_.batch_max_ms,
              opt_.stats_refresh_ms}) {
  if (opt_.migrations_dir.empty()) opt_.migrations_dir = default_migrations_dir();
  opt_.queue_capacity = std::max<std::size_t>(opt_.queue_capacity, 1);
  opt_.batch_max_rows = std::max(opt_.batch_max_rows, 1);
  opt_.batch_max_ms = std::max(opt_.batch_max_ms, 0);
  const std::string hint = " — pass --db PATH to a writable file";
  if (opt_.path.empty()) throw std::runtime_error("no database path given — pass --db PATH");

  const fs::path parent = fs::path(opt_.path).parent_path();
  if (!parent.empty()) {
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec)
      throw std::runtime_error("cannot open " + opt_.path + ": cannot create folder " + parent.string() +
                               ": " + ec.message() + hint);
  }
  try {
    writer_db_ = std::make_unique<Db>(opt_.path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX);
    // SQLite silently falls back to read-only for a write-protected file; refuse it up front.
    if (sqlite3_db_readonly(writer_db_->raw(), "main") == 1)
      throw SqliteError("the file is read-only (permission denied)", SQLITE_READONLY);
    configure(*writer_db_, opt_.busy_timeout_ms);
    auto wal = writer_db_->prepare("PRAGMA journal_mode=WAL");
    wal.step();
    if (wal.text(0) != "wal")
      throw SqliteError("cannot switch to WAL journal mode (got " + wal.text(0) + ")", SQLITE_ERROR);
    writer_db_->exec("PRAGMA synchronous=NORMAL");
  } catch (const SqliteError& e) {
    const int primary = e.code() & 0xff;
    // A damaged file is not fixed by another path: say what it is and what to do with it.
    if (primary == SQLITE_NOTADB || primary == SQLITE_CORRUPT)
      throw std::runtime_error("cannot open " + opt_.path + ": " + e.what() +
                               " — the file is not a SQLite database or is damaged: restore it from a backup "
                               "(docs/operations.md, \"Backup\"), or move it away and start again to create a new "
                               "one there, or pass --db PATH to use another file");
    throw std::runtime_error("cannot open " + opt_.path + ": " + e.what() + hint);
  }
  schema_version_ = apply_migrations(*writer_db_, opt_.migrations_dir);  // its errors name file and line

  read_db_ = std::make_unique<Db>(opt_.path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_FULLMUTEX);
  configure(*read_db_, opt_.busy_timeout_ms);
  counters_.queue_capacity = opt_.queue_capacity;
  counters_.retention = opt_.retention;
  opt_.full_retry_ms = std::max(opt_.full_retry_ms, 1);
  if (opt_.retention.enabled()) {
    opt_.retention.interval_ms = std::max(opt_.retention.interval_ms, 1);
    pruner_ = std::make_unique<Pruner>(*writer_db_, opt_.retention);
  }
  max_db_bytes_ = opt_.max_db_bytes;
  apply_max_db_bytes();
  struct stat st {};
  if (::stat(opt_.path.c_str(), &st) == 0) {
    file_dev_ = static_cast<std::uint64_t>(st.st_dev);
    file_ino_ = static_cast<std::uint64_t>(st.st_ino);
  }
  writer_ = std::thread(&SqliteStore::writer_loop, this);
}

SqliteStore::~SqliteStore() { close(); }

// ---- synchronous writes ------------------------------------------------------------------------

std::int64_t SqliteStore::begin_run(const std::string& name, std::int64_t started_ts_ms, const std::string& config_json) {
  std::lock_guard lk(read_mu_);
  try {
    auto s = read_db_->prepare("INSERT INTO runs (name, started_ts, config) VALUES (?1, ?2, ?3)");
    s.bind(1, std::string_view(name)).bind(2, started_ts_ms).bind(3, std::string_view(config_json)).run();
    return read_db_->last_insert_id();
  } catch (const SqliteError& e) {
    if (!is_full_or_io(e.code())) throw;
    // Reads still work on a full disk: the id the insert would have given (runs are never deleted).
    auto next = read_db_->prepare("SELECT COALESCE(MAX(id), 0) + 1 FROM runs");
    next.step();
    const std::int64_t id = next.i64(0);
    std::lock_guard q(mu_);
    pending_runs_.begin = PendingRunWrites::Begin{id, name, started_ts_ms, config_json};
    counters_.last_error = e.what();
    return id;
  }
}

void SqliteStore::end_run(std::int64_t run_id, std::int64_t stopped_ts_ms) {
  {
    std::lock_guard q(mu_);
    if (pending_runs_.begin && pending_runs_.begin->id == run_id) {  // not stored yet: ends with its start
      pending_runs_.end = {run_id, stopped_ts_ms};
      return;
    }
  }
  std::lock_guard lk(read_mu_);
  try {
    auto s = read_db_->prepare("UPDATE runs SET stopped_ts = ?1 WHERE id = ?2");
    s.bind(1, stopped_ts_ms).bind(2, run_id).run();
  } catch (const SqliteError& e) {
    if (!is_full_or_io(e.code())) throw;
    std::lock_guard q(mu_);
    pending_runs_.end = {run_id, stopped_ts_ms};
    counters_.last_error = e.what();
  }
}

SqliteStore::PendingRunWrites SqliteStore::take_pending_runs_for_write() {
  std::lock_guard lk(mu_);
  return pending_runs_;
}

void SqliteStore::write_pending_runs(Db& db, const PendingRunWrites& w) {
  if (w.begin) {
    auto s = db.prepare("INSERT INTO runs (id, name, started_ts, config) VALUES (?1, ?2, ?3, ?4)");
    s.bind(1, w.begin->id).bind(2, std::string_view(w.begin->name)).bind(3, w.begin->started_ts)
        .bind(4, std::string_view(w.begin->config)).run();
  }
  if (w.end) {
    auto s = db.prepare("UPDATE runs SET stopped_ts = ?1 WHERE id = ?2");
    s.bind(1, w.end->second).bind(2, w.end->first).run();
  }
}

void SqliteStore::clear_pending_runs(const PendingRunWrites& written) {
  std::lock_guard lk(mu_);
  if (written.begin && pending_runs_.begin && pending_runs_.begin->id == written.begin->id) pending_runs_.begin.reset();
  if (written.end && pending_runs_.end == written.end) pending_runs_.end.reset();
}

std::vector<std::int64_t> SqliteStore::put_reference_points(const std::vector<ReferencePoint>& points) {
  for (const auto& p : points)
    if (!p.p.allFinite()) throw std::invalid_argument("reference point " + p.name + " has a non-finite position");
  std::vector<std::int64_t> ids;
  std::lock_guard lk(read_mu_);
  Transaction tx(*read_db_);
  read_db_->exec("DELETE FROM reference_points");
  auto s = read_db_->prepare("INSERT INTO reference_points (id, name, x, y, z, ord) VALUES (?1, ?2, ?3, ?4, ?5, ?1)");
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto id = static_cast<std::int64_t>(i + 1);
    const auto& p = points[i];
    s.bind(1, id).bind(2, std::string_view(p.name)).bind(3, p.p.x()).bind(4, p.p.y()).bind(5, p.p.z()).run();
    s.reset();
    ids.push_back(id);
  }
  tx.commit();
  return ids;
}

// ---- asynchronous writes -----------------------------------------------------------------------

void SqliteStore::reject(const std::string& why) {
  std::lock_guard lk(mu_);
  ++counters_.rejected_rows;
  ++counters_.errors;
  counters_.last_error = why;
}

void SqliteStore::enqueue(Item item) {
  if (queue_.push(std::move(item)) == WriteQueue::Pushed::Closed) reject("row submitted after close() rejected");
}

void SqliteStore::flush() { queue_.flush(); }

void SqliteStore::close() {
  if (!queue_.close()) return;
  if (writer_.joinable()) writer_.join();
  // A run start or end still held (the disk was full at the last batch): one more try.
  if (const PendingRunWrites w = take_pending_runs_for_write(); !w.empty()) {
    try {
      Transaction tx(*writer_db_);
      write_pending_runs(*writer_db_, w);
      tx.commit();
      clear_pending_runs(w);
    } catch (const std::exception& e) {
      std::lock_guard lk(mu_);
      counters_.last_error = std::string("the run's start or end could not be stored: ") + e.what();
    }
  }
  std::lock_guard lk(mu_);
  if (counters_.state == "ok") counters_.state = "closed";  // "gone" and "full" stay: they say what happened
}

void SqliteStore::writer_loop() {
  os::set_thread_role("uwbfuse-store", os::ThreadRole::Normal);
  std::vector<Item> batch;
  batch.reserve(static_cast<std::size_t>(opt_.batch_max_rows));
  auto next_prune = Clock::now();
  bool refresh_stats = false;
  while (queue_.next_batch(batch, refresh_stats, pruner_ ? std::optional(next_prune) : std::nullopt)) {
    if (batch.empty()) {  // idle: a good moment to prune
      prune_if_due(next_prune);
      continue;
    }
    write_batch(batch, refresh_stats);
    if (pruner_) prune_if_due(next_prune);
    queue_.done(batch.size());
    batch.clear();
  }
}

void SqliteStore::apply_max_db_bytes() {
  const std::uint64_t bytes = max_db_bytes_.load();
  if (bytes == applied_max_db_bytes_) return;
  auto ps = writer_db_->prepare("PRAGMA page_size");
  ps.step();
  const std::int64_t page = std::max<std::int64_t>(ps.i64(0), 512);
  // SQLite's own ceiling when no quota is set; it never lowers the limit below the current size.
  const std::int64_t pages = bytes == 0 ? 4294967294LL : std::max<std::int64_t>(static_cast<std::int64_t>(bytes) / page, 1);
  auto set = writer_db_->prepare("PRAGMA max_page_count = " + std::to_string(pages));
  set.run();
  applied_max_db_bytes_ = bytes;
}

void SqliteStore::set_max_db_bytes(std::uint64_t bytes) { max_db_bytes_ = bytes; }

void SqliteStore::prune_if_due(Clock::time_point& next_prune) {
  const auto now = Clock::now();
  if (now < next_prune) return;
  PruneResult r;
  std::string error;
  const auto t0 = Clock::now();
  try {
    r = pruner_->step(os::wall_clock_ms());
  } catch (const std::exception& e) {
    error = e.what();
  }
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  // Old rows left: go on right after the next batch (or at once when idle), one short step at a time.
  next_prune = r.more && error.empty() ? Clock::now() : Clock::now() + std::chrono::milliseconds(opt_.retention.interval_ms);
  std::lock_guard lk(mu_);
  auto& c = counters_.retention_counters;
  ++c.steps;
  c.last_step_ts = os::wall_clock_ms();
  c.last_step_ms = ms;
  c.pruned_fixes += static_cast<std::uint64_t>(r.fixes);
  c.pruned_measurements += static_cast<std::uint64_t>(r.measurements);
  c.catching_up = r.more;
  if (!error.empty()) {
    ++c.errors;
    c.last_error = "pruning failed, retried in " + std::to_string(opt_.retention.interval_ms) + " ms: " + error;
  }
}

void SqliteStore::enter_full(const std::string& error, std::size_t rows) {
  next_full_probe_ = Clock::now() + std::chrono::milliseconds(opt_.full_retry_ms);
  std::lock_guard lk(mu_);
  ++counters_.errors;
  counters_.dropped_rows += rows;
  counters_.dropped_while_full += rows;
  counters_.last_error = error;
  if (full_) return;
  full_ = true;
  ++counters_.full_events;
  counters_.state = "full";
  const std::string dir = fs::absolute(opt_.path).parent_path().string();
  counters_.alarm =
      "writing stopped: " + error + ". New fixes and measurements are dropped (counted in dropped_rows) until "
      "a write succeeds again; the server keeps serving. Free disk space in " + dir +
      (opt_.max_db_bytes ? " or raise --db-max-mb" : "") +
      (opt_.retention.enabled() ? "; retention is pruning old rows" : ", or set a retention (--retain-fixes-days, --retain-fixes-rows)") +
      ". Writing is retried every " + std::to_string(opt_.full_retry_ms) + " ms.";
}

void SqliteStore::check_file() {
  const auto now = Clock::now();
  if (gone_ || now < next_file_check_) return;
  next_file_check_ = now + std::chrono::seconds(1);
  struct stat st {};
  const bool exists = ::stat(opt_.path.c_str(), &st) == 0;
  if (exists && static_cast<std::uint64_t>(st.st_dev) == file_dev_ && static_cast<std::uint64_t>(st.st_ino) == file_ino_)
    return;
  // SQLite would go on writing into the deleted (or moved-away) file, which vanishes at exit:
  // stop, and say so, rather than report those rows as stored.
  gone_ = true;
  std::lock_guard lk(mu_);
  counters_.state = "gone";
  counters_.alarm = "the database file " + fs::absolute(opt_.path).string() + " was " +
                    (exists ? "replaced by another file" : "deleted") +
                    " while serving: writing stopped, new fixes and measurements are dropped (counted in "
                    "dropped_while_gone); the " + std::to_string(counters_.written_fixes) + " fixes and " +
                    std::to_string(counters_.written_measurements) +
                    " measurements written before are in the old file and lost when serve stops. Restore "
                    "it from a backup (docs/operations.md) or restart serve to begin a new database.";
}

void SqliteStore::write_batch(std::vector<Item>& batch, bool refresh_stats) {
  check_file();
  if (gone_) {
    std::lock_guard lk(mu_);
    counters_.dropped_rows += batch.size();
    counters_.dropped_while_gone += batch.size();
    return;
  }
  // Writing stopped (disk full / I/O error): drop without touching SQLite until the next probe.
  if (full_ && Clock::now() < next_full_probe_) {
    std::lock_guard lk(mu_);
    counters_.dropped_rows += batch.size();
    counters_.dropped_while_full += batch.size();
    return;
  }
  try {
    apply_max_db_bytes();
  } catch (const std::exception& e) {
    record_error(std::string("cannot apply the database size limit: ") + e.what());
  }
  const auto t0 = Clock::now();
  // Stats are accumulated once, before the attempts, so a retried batch is not counted twice.
  std::uint64_t n_fix = 0, n_meas = 0, n_zone = 0;
  for (const auto& item : batch) {
    if (const auto* f = std::get_if<FixRecord>(&item)) {
      stats_book_.add(*f);
      ++n_fix;
    } else if (std::holds_alternative<MeasurementRow>(item)) {
      ++n_meas;
    } else {
      ++n_zone;
    }
  }
  // Keys not refreshed now stay marked as changed and go out with a later batch.
  const auto changed = refresh_stats ? stats_book_.take_changed()
                                     : std::vector<std::pair<StatsKey, fusion::stats::ErrorSummary>>{};
  const std::int64_t updated = os::wall_clock_ms();

  std::string error;
  const PendingRunWrites runs = take_pending_runs_for_write();
  for (int attempt = 0; attempt < 2; ++attempt) {
    try {
      Transaction tx(*writer_db_);
      // Before the rows: they may belong to a run whose start a full disk held back.
      write_pending_runs(*writer_db_, runs);
      auto fix_ins = writer_db_->prepare(
          "INSERT INTO fixes (run, tag, source, t, ts, x, y, z, sxx, syy, szz, sxy, vx, vy, vz, ref_point, err, quality) "
          "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18)");
      // Prepared only when the batch has measurements, so a batch of fixes does not depend on them.
      std::optional<Stmt> meas_ins;
      if (n_meas > 0)
        meas_ins.emplace(writer_db_->prepare(
            "INSERT INTO measurements (run, t, kind, tag, line, ts) VALUES (?1, ?2, ?3, ?4, ?5, ?6)"));
      std::optional<Stmt> zone_ins;
      if (n_zone > 0)
        zone_ins.emplace(writer_db_->prepare(
            "INSERT INTO zone_events (run, tag, zone, event, t, ts) VALUES (?1, ?2, ?3, ?4, ?5, ?6)"));
      for (const auto& item : batch) {
        if (const auto* f = std::get_if<FixRecord>(&item)) {
          fix_ins.bind(1, f->run_id).bind(2, std::string_view(f->tag))
              .bind(3, std::string_view(fusion::to_string(f->source))).bind(4, f->t).bind(5, f->ts_ms)
              .bind(6, f->p.x()).bind(7, f->p.y()).bind(8, f->p.z())
              .bind(9, f->sxx).bind(10, f->syy).bind(11, f->szz).bind(12, f->sxy)
              .bind(13, f->v.x()).bind(14, f->v.y()).bind(15, f->v.z()).bind(17, f->err)
              .bind(18, std::string_view(fusion::to_string(f->quality)));
          if (f->ref_point >= 0) fix_ins.bind(16, f->ref_point);
          fix_ins.run();
          fix_ins.reset();
        } else if (const auto* z = std::get_if<zones::ZoneEvent>(&item)) {
          zone_ins->bind(1, z->run).bind(2, std::string_view(z->tag)).bind(3, std::string_view(z->zone))
              .bind(4, std::string_view(z->enter ? "enter" : "exit")).bind(5, z->t).bind(6, z->ts).run();
          zone_ins->reset();
        } else {
          const auto& m = std::get<MeasurementRow>(item);
          meas_ins->bind(1, m.run).bind(2, m.t).bind(3, std::string_view(m.kind))
              .bind(4, std::string_view(m.tag)).bind(5, std::string_view(m.line)).bind(6, m.ts).run();
          meas_ins->reset();
        }
      }
      if (!changed.empty()) {
        auto up = writer_db_->prepare(
            "INSERT INTO stats (run, ref_point, source, n, mean, max, rmse, std, cep50, cep95, updated_ts) "
            "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11) "
            "ON CONFLICT (run, ref_point, source) DO UPDATE SET n = excluded.n, mean = excluded.mean, "
            "max = excluded.max, rmse = excluded.rmse, std = excluded.std, cep50 = excluded.cep50, "
            "cep95 = excluded.cep95, updated_ts = excluded.updated_ts");
        for (const auto& [key, s] : changed) {
          up.bind(1, key.run).bind(2, key.ref_point).bind(3, std::string_view(fusion::to_string(key.source)))
              .bind(4, static_cast<std::int64_t>(s.n)).bind(5, s.mean).bind(6, s.max).bind(7, s.rmse)
              .bind(8, s.std).bind(9, s.cep50).bind(10, s.cep95).bind(11, updated).run();
          up.reset();
        }
      }
      tx.commit();
      if (!runs.empty()) clear_pending_runs(runs);
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      std::lock_guard lk(mu_);
      counters_.written_fixes += n_fix;
      counters_.written_measurements += n_meas;
      counters_.written_zone_events += n_zone;
      ++counters_.batches;
      counters_.last_batch_ms = ms;
      counters_.last_commit_ts = os::wall_clock_ms();
      batch_seconds_.observe(ms / 1000.0);
      if (full_) {
        full_ = false;
        counters_.alarm.clear();
      }
      if (counters_.state == "error" || counters_.state == "full") counters_.state = "ok";  // recovered; last_error stays
      return;
    } catch (const std::exception& e) {
      if (const auto* se = dynamic_cast<const SqliteError*>(&e); se && is_full_or_io(se->code())) {
        enter_full(e.what(), batch.size());
        return;
      }
      error = e.what();
      record_error("batch of " + std::to_string(batch.size()) + " rows failed (attempt " +
                   std::to_string(attempt + 1) + " of 2): " + error);
      if (attempt == 0) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  std::lock_guard lk(mu_);
  counters_.dropped_rows += batch.size();
}

void SqliteStore::record_error(const std::string& what) {
  std::lock_guard lk(mu_);
  ++counters_.errors;
  counters_.state = "error";
  counters_.last_error = what;
}

StoreCounters SqliteStore::counters() const {
  std::lock_guard lk(mu_);
  StoreCounters c = counters_;
  c.queue_depth = queue_.depth();
  c.blocked_submits = queue_.blocked_submits();
  c.accepted_fixes = queue_.accepted_fixes();
  c.pending_run_writes = (pending_runs_.begin ? 1 : 0) + (pending_runs_.end ? 1 : 0);
  c.batch_seconds = batch_seconds_.snapshot();
  c.db_bytes = file_bytes(opt_.path);
  c.wal_bytes = file_bytes(opt_.path + "-wal");
  return c;
}

// ---- reads -------------------------------------------------------------------------------------

FixPage SqliteStore::fixes_page(const FixFilter& filter, std::optional<FixKey> after, int limit) {
  limit = std::max(limit, 1);
  FixPage page;
  std::lock_guard lk(read_mu_);
  FixSelect sel(*read_db_, filter);
  // One row more than asked tells whether another page follows, so the last page says so.
  sel.read(after, limit + 1, [&](const StoredFix& r) { page.fixes.push_back(r); });
  if (static_cast<int>(page.fixes.size()) > limit) {
    page.fixes.pop_back();
    page.next = page.fixes.back().key();
  }
  return page;
}

std::unique_ptr<FixCsvExport> SqliteStore::open_fixes_csv(const FixFilter& filter, std::optional<FixKey> after,
                                                   int rows_per_chunk) {
  // Check-then-open can overshoot by the number of racing callers; the limit is a resource guard,
  // not an exact quota.
  if (*open_exports_ >= opt_.max_csv_exports) return nullptr;
  return std::make_unique<FixCsvCursor>(opt_.path, filter, rows_per_chunk, after, open_exports_);
}

std::vector<StoredFix> SqliteStore::last_fixes() {
  std::vector<StoredFix> out;
  std::lock_guard lk(read_mu_);
  // Distinct tags by skip-scan over fixes_tag_ts: one index seek per tag, not a table scan.
  auto tags = read_db_->prepare(
      "WITH RECURSIVE tags(tag) AS (SELECT MIN(tag) FROM fixes UNION ALL "
      "SELECT (SELECT MIN(tag) FROM fixes WHERE tag > tags.tag) FROM tags WHERE tags.tag IS NOT NULL) "
      "SELECT tag FROM tags WHERE tag IS NOT NULL LIMIT 1000");
  auto last = read_db_->prepare(std::string("SELECT ") + kFixSelectColumns +
                                " FROM fixes WHERE tag = ?1 AND source = ?2 ORDER BY ts DESC, id DESC LIMIT 1");
  while (tags.step()) {
    const std::string tag = tags.text(0);
    for (auto src : {fusion::FixSource::Uwb, fusion::FixSource::Fused}) {
      last.bind(1, std::string_view(tag)).bind(2, std::string_view(fusion::to_string(src)));
      if (last.step()) out.push_back(read_fix_row(last));
      last.reset();
    }
  }
  return out;
}

std::vector<StoredReferencePoint> SqliteStore::reference_points() {
  std::vector<StoredReferencePoint> out;
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("SELECT id, name, x, y, z FROM reference_points ORDER BY ord, id");
  while (s.step()) out.push_back({s.i64(0), {s.text(1), {s.f64(2), s.f64(3), s.f64(4)}}});
  return out;
}

namespace {
RunInfo read_run(const Stmt& s) {
  return {s.i64(0), s.text(1), s.i64(2), s.opt_i64(3), s.text(4)};
}
}  // namespace

std::vector<RunInfo> SqliteStore::runs(int max_runs) {
  std::vector<RunInfo> out;
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare(
      "SELECT * FROM (SELECT id, name, started_ts, stopped_ts, config FROM runs ORDER BY id DESC LIMIT ?1) "
      "ORDER BY id");
  s.bind(1, std::max(max_runs, 0));
  while (s.step()) out.push_back(read_run(s));
  return out;
}

std::optional<RunInfo> SqliteStore::run(std::int64_t id) {
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("SELECT id, name, started_ts, stopped_ts, config FROM runs WHERE id = ?1");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return read_run(s);
}

std::optional<std::int64_t> SqliteStore::latest_run() {
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("SELECT MAX(id) FROM runs");
  s.step();
  return s.opt_i64(0);
}

std::uint64_t SqliteStore::for_each_recording_line(std::int64_t run_id,
                                             const std::function<void(std::string_view)>& out) {
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("SELECT line FROM measurements WHERE run = ?1 ORDER BY id");
  s.bind(1, run_id);
  std::uint64_t rows = 0;
  while (s.step()) {
    out(s.text(0));
    ++rows;
  }
  return rows;
}

std::vector<StatRow> SqliteStore::stats(std::int64_t run_id) {
  std::vector<StatRow> out;
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare(
      "SELECT ref_point, source, n, mean, max, rmse, std, cep50, cep95, updated_ts FROM stats "
      "WHERE run = ?1 ORDER BY ref_point, source");
  s.bind(1, run_id);
  while (s.step()) {
    StatRow r;
    r.ref_point = s.i64(0);
    r.source = s.text(1) == "fused" ? fusion::FixSource::Fused : fusion::FixSource::Uwb;
    r.summary.n = static_cast<std::size_t>(s.i64(2));
    r.summary.mean = s.f64(3);
    r.summary.max = s.f64(4);
    r.summary.rmse = s.f64(5);
    r.summary.std = s.f64(6);
    r.summary.cep50 = s.f64(7);
    r.summary.cep95 = s.f64(8);
    r.updated_ts = s.i64(9);
    out.push_back(r);
  }
  return out;
}

}  // namespace uwbfuse::server::store
