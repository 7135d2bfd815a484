#include "server/store/sqlite_store.h"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "server/os/thread_role.h"
#include "server/os/wall_clock.h"
#include "server/store/batch_kinds.h"

// The SQLite engine's writer thread: it takes batches off the queue, commits them, refreshes the
// statistics, prunes by the retention policy, and runs the full-disk and deleted-file state
// machines (docs/storage.md, "Writing"). Nothing here runs on a caller's thread.
namespace uwbfuse::server::store {
namespace fs = std::filesystem;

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
  count_prune_step(counters_.retention_counters, r, ms, os::wall_clock_ms(), error, opt_.retention.interval_ms);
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
  const BatchKinds n = add_batch(stats_book_, batch);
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
      if (n.measurements > 0)
        meas_ins.emplace(writer_db_->prepare(
            "INSERT INTO measurements (run, t, kind, tag, line, ts) VALUES (?1, ?2, ?3, ?4, ?5, ?6)"));
      std::optional<Stmt> zone_ins;
      if (n.zone_events > 0)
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
      counters_.written_fixes += n.fixes;
      counters_.written_measurements += n.measurements;
      counters_.written_zone_events += n.zone_events;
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

}  // namespace uwbfuse::server::store
