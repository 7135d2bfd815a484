// Store: the administrative tables written one row at a time through the API — single reference
// points, run stop, arrivals, API tokens. All synchronous, on the read connection under its mutex,
// every value bound as a parameter (no SQL is ever built from request text).
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "server/store/sqlite_store.h"
#include "server/store/token_query.h"

namespace uwbfuse::server::store {
namespace {

void check_point(const ReferencePoint& p) {
  if (!p.p.allFinite()) throw std::invalid_argument("reference point " + p.name + " has a non-finite position");
}

int changes(const Db& db) { return sqlite3_changes(db.raw()); }

}  // namespace

StoredReferencePoint SqliteStore::add_reference_point(const ReferencePoint& point) {
  check_point(point);
  std::lock_guard lk(read_mu_);
  Transaction tx(*read_db_);
  auto next = read_db_->prepare("SELECT COALESCE(MAX(id), 0) + 1, COALESCE(MAX(ord), 0) + 1 FROM reference_points");
  next.step();
  const std::int64_t id = next.i64(0), ord = next.i64(1);
  auto s = read_db_->prepare("INSERT INTO reference_points (id, name, x, y, z, ord) VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
  s.bind(1, id).bind(2, std::string_view(point.name)).bind(3, point.p.x()).bind(4, point.p.y()).bind(5, point.p.z())
      .bind(6, ord).run();
  tx.commit();
  return {id, point};
}

bool SqliteStore::update_reference_point(std::int64_t id, const ReferencePoint& point) {
  check_point(point);
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("UPDATE reference_points SET name = ?2, x = ?3, y = ?4, z = ?5 WHERE id = ?1");
  s.bind(1, id).bind(2, std::string_view(point.name)).bind(3, point.p.x()).bind(4, point.p.y()).bind(5, point.p.z()).run();
  return changes(*read_db_) == 1;
}

bool SqliteStore::delete_reference_point(std::int64_t id) {
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("DELETE FROM reference_points WHERE id = ?1");
  s.bind(1, id).run();
  return changes(*read_db_) == 1;
}

std::optional<StoredReferencePoint> SqliteStore::reference_point(std::int64_t id) {
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("SELECT id, name, x, y, z FROM reference_points WHERE id = ?1");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return StoredReferencePoint{s.i64(0), {s.text(1), {s.f64(2), s.f64(3), s.f64(4)}}};
}

bool SqliteStore::stop_run(std::int64_t run_id, std::int64_t stopped_ts_ms) {
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("UPDATE runs SET stopped_ts = ?1 WHERE id = ?2 AND stopped_ts IS NULL");
  s.bind(1, stopped_ts_ms).bind(2, run_id).run();
  return changes(*read_db_) == 1;
}

ArrivalRecord SqliteStore::add_arrival(std::int64_t run, const std::string& tag, std::int64_t ref_point,
                                 std::optional<double> t, std::int64_t ts_ms) {
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("INSERT INTO arrivals (run, tag, ref_point, t, ts) VALUES (?1, ?2, ?3, ?4, ?5)");
  s.bind(1, run).bind(2, std::string_view(tag)).bind(3, ref_point).bind(5, ts_ms);
  if (t) s.bind(4, *t);  // unbound = NULL
  s.run();
  return {read_db_->last_insert_id(), run, tag, ref_point, t, ts_ms};
}

std::vector<ArrivalRecord> SqliteStore::arrivals(std::int64_t run, int max_rows) {
  std::vector<ArrivalRecord> out;
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare(
      "SELECT * FROM (SELECT id, run, tag, ref_point, t, ts FROM arrivals WHERE run = ?1 ORDER BY id DESC LIMIT ?2) "
      "ORDER BY id");
  s.bind(1, run).bind(2, std::max(max_rows, 0));
  while (s.step())
    out.push_back({s.i64(0), s.i64(1), s.text(2), s.i64(3),
                   s.is_null(4) ? std::nullopt : std::optional<double>(s.f64(4)), s.i64(5)});
  return out;
}

std::int64_t SqliteStore::add_token(const std::string& name, const std::string& role, const std::string& hash_hex,
                              std::int64_t created_ts_ms) {
  if (role != "read" && role != "admin") throw std::invalid_argument("token role must be 'read' or 'admin'");
  if (hash_hex.size() != 64) throw std::invalid_argument("token hash must be 64 hex digits (SHA-256)");
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("INSERT INTO api_tokens (name, role, hash, created_ts) VALUES (?1, ?2, ?3, ?4)");
  s.bind(1, std::string_view(name)).bind(2, std::string_view(role)).bind(3, std::string_view(hash_hex))
      .bind(4, created_ts_ms).run();
  return read_db_->last_insert_id();
}

bool SqliteStore::revoke_token(std::int64_t id) {
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("UPDATE api_tokens SET revoked = 1 WHERE id = ?1 AND revoked = 0");
  s.bind(1, id).run();
  return changes(*read_db_) == 1;
}

void SqliteStore::touch_token(std::int64_t id, std::int64_t used_ts_ms) {
  std::lock_guard lk(read_mu_);
  try {
    auto s = read_db_->prepare("UPDATE api_tokens SET last_used_ts = ?2 WHERE id = ?1");
    s.bind(1, id).bind(2, used_ts_ms).run();
  } catch (const SqliteError&) {
    // Best effort: `last used` is informational, and a full disk must not turn every
    // authenticated request into a 500.
  }
}

std::vector<TokenRecord> SqliteStore::tokens(bool active_only, int max_rows) {
  std::vector<TokenRecord> out;
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare(kTokensSql);
  s.bind(1, active_only ? 1 : 0).bind(2, std::max(max_rows, 0));
  while (s.step()) out.push_back(read_token_row(s));
  return out;
}

std::optional<TokenRecord> SqliteStore::token_by_hash(const std::string& hash_hex) {
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare(kTokenByHashSql);
  s.bind(1, std::string_view(hash_hex));
  if (!s.step()) return std::nullopt;
  return read_token_row(s);
}

void SqliteStore::put_antenna_delays(const std::vector<AntennaDelayRecord>& delays) {
  for (const auto& d : delays) {
    if (d.kind != "anchor" && d.kind != "tag") throw std::invalid_argument("antenna delay kind must be anchor or tag, got " + d.kind);
    if (d.id.empty()) throw std::invalid_argument("antenna delay device id must not be empty");
    if (!std::isfinite(d.delta_m) || !std::isfinite(d.sigma_m) || d.sigma_m < 0)
      throw std::invalid_argument("antenna delay of " + d.id + " is not a finite delta with a sigma >= 0");
  }
  std::lock_guard lk(read_mu_);
  Transaction tx(*read_db_);
  auto s = read_db_->prepare(
      "INSERT OR REPLACE INTO antenna_delays (kind, id, delta_m, sigma_m, source, updated_ts) VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
  for (const auto& d : delays) {
    s.bind(1, std::string_view(d.kind)).bind(2, std::string_view(d.id)).bind(3, d.delta_m).bind(4, d.sigma_m)
        .bind(5, std::string_view(d.source)).bind(6, d.updated_ts).run();
    s.reset();
  }
  tx.commit();
}

std::vector<AntennaDelayRecord> SqliteStore::antenna_delays() {
  std::vector<AntennaDelayRecord> out;
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("SELECT kind, id, delta_m, sigma_m, source, updated_ts FROM antenna_delays ORDER BY kind, id");
  while (s.step()) out.push_back({s.text(0), s.text(1), s.f64(2), s.f64(3), s.text(4), s.i64(5)});
  return out;
}

}  // namespace uwbfuse::server::store
