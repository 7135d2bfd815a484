#include "server/store/postgres/pg_store.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "server/os/thread_role.h"
#include "server/os/wall_clock.h"
#include "server/store/fix_quality.h"
#include "server/store/migrations.h"
#include "server/store/postgres/pg_fix_csv.h"
#include "server/store/fix_query.h"
#include "server/store/postgres/pg_migrations.h"

namespace uwbfuse::server::store {
namespace {

using pg::Conn;
using pg::PgError;
using pg::Stmt;

constexpr const char* kFixCopySql =
    "COPY fixes (run, tag, source, t, ts, x, y, z, sxx, syy, szz, sxy, vx, vy, vz, ref_point, err, quality) FROM STDIN";
constexpr const char* kMeasurementCopySql = "COPY measurements (run, t, kind, tag, line, ts) FROM STDIN";

void tab(std::string& out) { out += '\t'; }

void copy_fix(std::string& out, const FixRecord& f) {
  pg::copy_int(out, f.run_id), tab(out);
  pg::copy_text(out, f.tag), tab(out);
  out += fusion::to_string(f.source), tab(out);
  pg::copy_double(out, f.t), tab(out);
  pg::copy_int(out, f.ts_ms), tab(out);
  for (const double v : {f.p.x(), f.p.y(), f.p.z(), f.sxx, f.syy, f.szz, f.sxy, f.v.x(), f.v.y(), f.v.z()})
    pg::copy_double(out, v), tab(out);
  if (f.ref_point >= 0) pg::copy_int(out, f.ref_point); else pg::copy_null(out);
  tab(out);
  pg::copy_double(out, f.err), tab(out);
  out += fusion::to_string(f.quality);
  out += '\n';
}

void copy_measurement(std::string& out, const MeasurementRow& m) {
  pg::copy_int(out, m.run), tab(out);
  pg::copy_double(out, m.t), tab(out);
  pg::copy_text(out, m.kind), tab(out);
  pg::copy_text(out, m.tag), tab(out);
  pg::copy_text(out, m.line), tab(out);
  pg::copy_int(out, m.ts);
  out += '\n';
}

RunInfo read_run(const Stmt& s) { return {s.i64(0), s.text(1), s.i64(2), s.opt_i64(3), s.text(4)}; }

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

void PgStore::writer_loop() {
  os::set_thread_role("uwbfuse-store", os::ThreadRole::Normal);
  std::vector<Item> batch;
  batch.reserve(static_cast<std::size_t>(opt_.batch_max_rows));
  auto next_prune = opt_.retention.enabled() ? Clock::now() : Clock::time_point::max();
  auto next_size = Clock::now();
  bool refresh_stats = false;
  while (queue_.next_batch(batch, refresh_stats, std::min(next_prune, next_size))) {
    if (!batch.empty()) write_batch(batch, refresh_stats);
    if (opt_.retention.enabled()) prune_if_due(next_prune);
    refresh_db_bytes(next_size);
    if (batch.empty()) continue;
    queue_.done(batch.size());
    batch.clear();
  }
}

void PgStore::commit_batch(const std::vector<Item>& batch,
                           const std::vector<std::pair<StatsKey, fusion::stats::ErrorSummary>>& changed,
                           std::int64_t updated) {
  Conn& c = *writer_db_;
  if (!c.ok()) c.reconnect();
  std::string fixes, measurements;
  for (const auto& item : batch) {
    if (const auto* f = std::get_if<FixRecord>(&item)) copy_fix(fixes, *f);
    else if (const auto* m = std::get_if<MeasurementRow>(&item)) copy_measurement(measurements, *m);
  }
  pg::Transaction tx(c);
  if (!fixes.empty()) c.copy_in(kFixCopySql, fixes);
  if (!measurements.empty()) c.copy_in(kMeasurementCopySql, measurements);
  for (const auto& item : batch) {
    const auto* z = std::get_if<zones::ZoneEvent>(&item);
    if (!z) continue;
    auto s = c.prepare("INSERT INTO zone_events (run, tag, zone, event, t, ts) VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
    s.bind(1, z->run).bind(2, std::string_view(z->tag)).bind(3, std::string_view(z->zone))
        .bind(4, std::string_view(z->enter ? "enter" : "exit")).bind(5, z->t).bind(6, z->ts).run();
  }
  for (const auto& [key, s] : changed) {
    auto up = c.prepare(
        "INSERT INTO stats (run, ref_point, source, n, mean, max, rmse, std, cep50, cep95, updated_ts) "
        "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11) "
        "ON CONFLICT (run, ref_point, source) DO UPDATE SET n = excluded.n, mean = excluded.mean, "
        "max = excluded.max, rmse = excluded.rmse, std = excluded.std, cep50 = excluded.cep50, "
        "cep95 = excluded.cep95, updated_ts = excluded.updated_ts");
    up.bind(1, key.run).bind(2, key.ref_point).bind(3, std::string_view(fusion::to_string(key.source)))
        .bind(4, static_cast<std::int64_t>(s.n)).bind(5, s.mean).bind(6, s.max).bind(7, s.rmse)
        .bind(8, s.std).bind(9, s.cep50).bind(10, s.cep95).bind(11, updated).run();
  }
  tx.commit();
}

void PgStore::set_unreachable(const std::string& error) {
  std::lock_guard lk(mu_);
  ++counters_.errors;
  counters_.last_error = error;
  if (unreachable_) return;
  unreachable_ = true;
  queue_.wake_blocked();  // blocked submits now drop instead of waiting
  ++counters_.unreachable_events;
  counters_.state = "unreachable";
  counters_.alarm = "the database is unreachable: " + error + ". The writer holds its batch and retries it every " +
                    std::to_string(opt_.full_retry_ms) + " ms; new rows wait in the queue (" +
                    std::to_string(opt_.queue_capacity) +
                    " rows) and are dropped, counted in dropped_while_unreachable, only once it is full. "
                    "Bring PostgreSQL back (or check the network to it); the server keeps tracking and serving.";
}

void PgStore::write_batch(std::vector<Item>& batch, bool refresh_stats) {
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
  const auto changed = refresh_stats ? stats_book_.take_changed()
                                     : std::vector<std::pair<StatsKey, fusion::stats::ErrorSummary>>{};
  const std::int64_t updated = os::wall_clock_ms();
  int other_failures = 0;
  // While stopping, an unreachable database gets this long before the held rows are given up.
  const auto give_up = Clock::now() + std::chrono::seconds(10);
  for (;;) {
    const auto t0 = Clock::now();
    try {
      commit_batch(batch, changed, updated);
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      std::lock_guard lk(mu_);
      counters_.written_fixes += n_fix;
      counters_.written_measurements += n_meas;
      counters_.written_zone_events += n_zone;
      ++counters_.batches;
      counters_.last_batch_ms = ms;
      counters_.last_commit_ts = os::wall_clock_ms();
      batch_seconds_.observe(ms / 1000.0);
      if (unreachable_) {
        unreachable_ = false;
        counters_.alarm.clear();
      }
      if (counters_.state == "error" || counters_.state == "unreachable") counters_.state = "ok";
      return;
    } catch (const PgError& e) {
      if (e.connection_lost()) {
        set_unreachable(e.what());
        if (closing_ && Clock::now() >= give_up) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(opt_.full_retry_ms));
        continue;
      }
      {
        std::lock_guard lk(mu_);
        ++counters_.errors;
        counters_.state = "error";
        counters_.last_error = "batch of " + std::to_string(batch.size()) + " rows failed (attempt " +
                               std::to_string(other_failures + 1) + " of 2): " + e.what();
      }
      if (++other_failures >= 2) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    } catch (const std::exception& e) {
      std::lock_guard lk(mu_);
      ++counters_.errors;
      counters_.state = "error";
      counters_.last_error = std::string("batch failed: ") + e.what();
      break;
    }
  }
  std::lock_guard lk(mu_);
  counters_.dropped_rows += batch.size();
  if (unreachable_) counters_.dropped_while_unreachable += batch.size();
}

void PgStore::prune_if_due(Clock::time_point& next_prune) {
  const auto now = Clock::now();
  if (now < next_prune) return;
  PruneResult r;
  std::string error;
  const auto t0 = Clock::now();
  try {
    Conn& c = *writer_db_;
    if (!c.ok()) c.reconnect();
    const int limit = std::max(opt_.retention.batch_rows, 1);
    const std::int64_t now_ms = os::wall_clock_ms();
    pg::Transaction tx(c);
    const auto table = [&](const TableRetention& t, const char* name, const char* old_sql) {
      std::int64_t n = 0;
      if (t.max_age_days > 0) {
        auto del = c.prepare(old_sql);
        del.bind(1, now_ms - static_cast<std::int64_t>(std::llround(t.max_age_days * 86'400'000.0))).bind(2, limit).run();
        n += del.changes();
      }
      if (t.max_rows > 0 && n < limit) {
        // Ids from several writers are not dense: the bound counts rows, not ids.
        auto bound = c.prepare(std::string("SELECT id FROM ") + name + " ORDER BY id DESC OFFSET ?1 LIMIT 1");
        bound.bind(1, t.max_rows);
        if (bound.step()) {
          auto del = c.prepare(delete_beyond_rows_sql(name));
          del.bind(1, bound.i64(0)).bind(2, limit - n).run();
          n += del.changes();
        }
      }
      if (n >= limit) r.more = true;
      return n;
    };
    r.fixes = table(opt_.retention.fixes, "fixes", kDeleteOldFixesSql);
    r.measurements = table(opt_.retention.measurements, "measurements", kDeleteOldMeasurementsSql);
    tx.commit();
  } catch (const std::exception& e) {
    error = e.what();
  }
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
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

void PgStore::refresh_db_bytes(Clock::time_point& next) {
  if (Clock::now() < next) return;
  next = Clock::now() + std::chrono::seconds(5);
  try {
    Conn& c = *writer_db_;
    if (!c.ok()) return;  // the next batch reconnects
    auto s = c.prepare("SELECT pg_database_size(current_database())");
    s.step();
    std::lock_guard lk(mu_);
    counters_.db_bytes = static_cast<std::uint64_t>(s.i64(0));
  } catch (const std::exception&) {
    // Informational only; the writer's own errors are counted where they happen.
  }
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

// ---- reads -------------------------------------------------------------------------------------

FixPage PgStore::fixes_page(const FixFilter& filter, std::optional<FixKey> after, int limit) {
  limit = std::max(limit, 1);
  return with_read([&](Conn& c) {
    FixPage page;
    auto s = c.prepare(fix_select_sql(filter, false));
    bind_fix_select(s, filter, after, std::nullopt, limit + 1);
    while (s.step()) page.fixes.push_back(read_fix_row(s));
    if (static_cast<int>(page.fixes.size()) > limit) {
      page.fixes.pop_back();
      page.next = page.fixes.back().key();
    }
    return page;
  });
}

std::unique_ptr<FixCsvExport> PgStore::open_fixes_csv(const FixFilter& filter, std::optional<FixKey> after,
                                                      int rows_per_chunk) {
  if (*open_exports_ >= opt_.max_csv_exports) return nullptr;
  return std::make_unique<PgFixCsvCursor>(opt_.path, filter, rows_per_chunk, after, open_exports_);
}

std::vector<StoredFix> PgStore::last_fixes() {
  return with_read([&](Conn& c) {
    std::vector<StoredFix> out;
    // Distinct tags by a recursive skip-scan of fixes_tag_ts, one index probe per tag, then the
    // newest fix per (tag, source) by a backward probe of fixes_tag_source_ts.
    auto s = c.prepare(std::string(
        "WITH RECURSIVE tags(tag) AS (SELECT MIN(tag) FROM fixes UNION ALL "
        "SELECT (SELECT MIN(tag) FROM fixes WHERE tag > tags.tag) FROM tags WHERE tags.tag IS NOT NULL) "
        "SELECT l.* FROM (SELECT tag FROM tags WHERE tag IS NOT NULL LIMIT 1000) AS t "
        "CROSS JOIN (VALUES ('uwb'), ('fused')) AS src(source) "
        "CROSS JOIN LATERAL (SELECT ") + kFixSelectColumns +
        " FROM fixes WHERE fixes.tag = t.tag AND fixes.source = src.source ORDER BY ts DESC, id DESC LIMIT 1) AS l "
        "ORDER BY l.tag, CASE l.source WHEN 'uwb' THEN 0 ELSE 1 END");
    while (s.step()) out.push_back(read_fix_row(s));
    return out;
  });
}

std::vector<StoredReferencePoint> PgStore::reference_points() {
  return with_read([&](Conn& c) {
    std::vector<StoredReferencePoint> out;
    auto s = c.prepare("SELECT id, name, x, y, z FROM reference_points ORDER BY ord, id");
    while (s.step()) out.push_back({s.i64(0), {s.text(1), {s.f64(2), s.f64(3), s.f64(4)}}});
    return out;
  });
}

std::vector<RunInfo> PgStore::runs(int max_runs) {
  return with_read([&](Conn& c) {
    std::vector<RunInfo> out;
    auto s = c.prepare(
        "SELECT * FROM (SELECT id, name, started_ts, stopped_ts, config FROM runs ORDER BY id DESC LIMIT ?1) AS r "
        "ORDER BY id");
    s.bind(1, std::max(max_runs, 0));
    while (s.step()) out.push_back(read_run(s));
    return out;
  });
}

std::optional<RunInfo> PgStore::run(std::int64_t id) {
  return with_read([&](Conn& c) -> std::optional<RunInfo> {
    auto s = c.prepare("SELECT id, name, started_ts, stopped_ts, config FROM runs WHERE id = ?1");
    s.bind(1, id);
    if (!s.step()) return std::nullopt;
    return read_run(s);
  });
}

std::optional<std::int64_t> PgStore::latest_run() {
  return with_read([&](Conn& c) {
    auto s = c.prepare("SELECT MAX(id) FROM runs");
    s.step();
    return s.opt_i64(0);
  });
}

std::uint64_t PgStore::for_each_recording_line(std::int64_t run_id, const std::function<void(std::string_view)>& out) {
  return with_read([&](Conn& c) {
    auto s = c.prepare("SELECT line FROM measurements WHERE run = ?1 ORDER BY id");
    s.bind(1, run_id).stream();
    std::uint64_t rows = 0;
    while (s.step()) {
      out(s.view(0));
      ++rows;
    }
    return rows;
  });
}

std::vector<StatRow> PgStore::stats(std::int64_t run_id) {
  return with_read([&](Conn& c) {
    std::vector<StatRow> out;
    auto s = c.prepare(
        "SELECT ref_point, source, n, mean, max, rmse, std, cep50, cep95, updated_ts FROM stats "
        "WHERE run = ?1 ORDER BY ref_point, source");
    s.bind(1, run_id);
    while (s.step()) {
      StatRow r;
      r.ref_point = s.i64(0);
      r.source = s.view(1) == "fused" ? fusion::FixSource::Fused : fusion::FixSource::Uwb;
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
  });
}

}  // namespace uwbfuse::server::store
