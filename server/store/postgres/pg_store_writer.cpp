#include "server/store/postgres/pg_store.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "server/os/thread_role.h"
#include "server/os/wall_clock.h"
#include "server/store/batch_kinds.h"
#include "server/store/fix_quality.h"

// The PostgreSQL engine's writer thread: each batch off the queue COPYed in one transaction, the
// statistics refreshed, retention pruned, and an unreachable server retried with the batch held
// and new rows waiting in the bounded queue (docs/storage.md, "Writing"). Nothing here runs on a
// caller's thread.
namespace uwbfuse::server::store {
namespace {

using pg::Conn;
using pg::PgError;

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

}  // namespace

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
  const BatchKinds n = add_batch(stats_book_, batch);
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
      counters_.written_fixes += n.fixes;
      counters_.written_measurements += n.measurements;
      counters_.written_zone_events += n.zone_events;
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
  count_prune_step(counters_.retention_counters, r, ms, os::wall_clock_ms(), error, opt_.retention.interval_ms);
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

}  // namespace uwbfuse::server::store
