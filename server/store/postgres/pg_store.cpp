#include "server/store/postgres/pg_store.h"

#include <algorithm>
#include <stdexcept>

#include "server/store/migrations.h"
#include "server/store/postgres/pg_migrations.h"

namespace uwbfuse::server::store {
namespace {

using pg::Conn;
using pg::PgError;

std::string open_hint() {
  return " — check that PostgreSQL is running and accepts this URI (psql with the same URI should connect), "
         "or pass --db PATH to use a SQLite file instead";
}

}  // namespace

PgStore::PgStore(StoreOptions options)
    : opt_(std::move(options)),
      shown_(pg::redact_uri(opt_.path)),
      stats_book_(opt_.stats),
      queue_({opt_.queue_capacity, static_cast<std::size_t>(std::max(opt_.batch_max_rows, 1)), opt_.batch_max_ms,
              opt_.stats_refresh_ms}) {
  if (opt_.migrations_dir.empty()) opt_.migrations_dir = default_migrations_dir();
  opt_.queue_capacity = std::max<std::size_t>(opt_.queue_capacity, 1);
  opt_.batch_max_rows = std::max(opt_.batch_max_rows, 1);
  opt_.batch_max_ms = std::max(opt_.batch_max_ms, 0);
  opt_.full_retry_ms = std::max(opt_.full_retry_ms, 1);
  if (opt_.max_db_bytes != 0)
    throw std::runtime_error("--db-max-mb limits a SQLite file; on PostgreSQL set a quota in the database "
                             "(or a retention: --retain-fixes-days, --retain-fixes-rows) and drop --db-max-mb");
  try {
    writer_db_ = std::make_unique<Conn>(opt_.path);
    schema_version_ = pg::apply_migrations(*writer_db_, opt_.migrations_dir);
    read_db_ = std::make_unique<Conn>(opt_.path);
  } catch (const PgError& e) {
    throw std::runtime_error(std::string(e.what()) + open_hint());
  }
  counters_.engine = "postgresql";
  counters_.queue_capacity = opt_.queue_capacity;
  counters_.retention = opt_.retention;
  if (opt_.retention.enabled()) opt_.retention.interval_ms = std::max(opt_.retention.interval_ms, 1);
  writer_ = std::thread(&PgStore::writer_loop, this);
}

PgStore::~PgStore() { close(); }

// ---- synchronous writes ------------------------------------------------------------------------

std::int64_t PgStore::begin_run(const std::string& name, std::int64_t started_ts_ms, const std::string& config_json) {
  return with_read([&](Conn& c) {
    auto s = c.prepare("INSERT INTO runs (name, started_ts, config) VALUES (?1, ?2, ?3) RETURNING id");
    s.bind(1, std::string_view(name)).bind(2, started_ts_ms).bind(3, std::string_view(config_json));
    s.step();
    return s.i64(0);
  });
}

void PgStore::end_run(std::int64_t run_id, std::int64_t stopped_ts_ms) {
  try {
    with_read([&](Conn& c) {
      auto s = c.prepare("UPDATE runs SET stopped_ts = ?1 WHERE id = ?2");
      s.bind(1, stopped_ts_ms).bind(2, run_id).run();
    });
  } catch (const PgError& e) {
    // As on SQLite, ending a run never throws for the database: say it, and the run stays open.
    std::lock_guard lk(mu_);
    ++counters_.errors;
    counters_.last_error = std::string("the end of run ") + std::to_string(run_id) + " could not be stored: " + e.what();
  }
}

bool PgStore::stop_run(std::int64_t run_id, std::int64_t stopped_ts_ms) {
  return with_read([&](Conn& c) {
    auto s = c.prepare("UPDATE runs SET stopped_ts = ?1 WHERE id = ?2 AND stopped_ts IS NULL");
    s.bind(1, stopped_ts_ms).bind(2, run_id).run();
    return s.changes() == 1;
  });
}

// ---- asynchronous writes -----------------------------------------------------------------------

void PgStore::reject(const std::string& why) {
  std::lock_guard lk(mu_);
  ++counters_.rejected_rows;
  ++counters_.errors;
  counters_.last_error = why;
}

void PgStore::enqueue(Item item) {
  // While the database is down the writer cannot make room: a full queue drops rather than stall
  // the pipeline.
  const auto pushed = queue_.push(std::move(item), [this] { return unreachable_.load(); });
  if (pushed == WriteQueue::Pushed::Closed) return reject("row submitted after close() rejected");
  if (pushed == WriteQueue::Pushed::Dropped) {
    std::lock_guard lk(mu_);
    ++counters_.dropped_rows;
    ++counters_.dropped_while_unreachable;
  }
}

void PgStore::flush() { queue_.flush(); }

void PgStore::close() {
  closing_ = true;
  if (!queue_.close()) return;
  if (writer_.joinable()) writer_.join();
  std::lock_guard lk(mu_);
  if (counters_.state == "ok") counters_.state = "closed";
}

StoreCounters PgStore::counters() const {
  std::lock_guard lk(mu_);
  StoreCounters c = counters_;
  c.queue_depth = queue_.depth();
  c.blocked_submits = queue_.blocked_submits();
  c.accepted_fixes = queue_.accepted_fixes();
  c.batch_seconds = batch_seconds_.snapshot();
  return c;
}

void PgStore::set_max_db_bytes(std::uint64_t bytes) {
  if (bytes != 0) throw std::invalid_argument("a size limit applies to a SQLite file; set a quota in PostgreSQL instead");
}

}  // namespace uwbfuse::server::store
