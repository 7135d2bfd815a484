#include "server/store/sqlite_store.h"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "server/store/migrations.h"

namespace uwbfuse::server::store {
namespace fs = std::filesystem;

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
    // Each fix lands in five indexes, three of them keyed by tag first: with hundreds of tags
    // every batch touches a leaf page per tag and index, more than SQLite's default 2 MB page
    // cache holds, and the writer would read back the pages it has just written.
    writer_db_->exec("PRAGMA cache_size=-65536");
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

}  // namespace uwbfuse::server::store
