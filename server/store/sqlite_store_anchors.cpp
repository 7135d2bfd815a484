// Store: the anchor set and the versions of the layouts it replaced (migration 005). Synchronous,
// on the read connection under its mutex; a replacement and the version it keeps commit together.
#include <chrono>
#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "server/store/sqlite_store.h"
#include "server/os/wall_clock.h"
#include "server/store/anchor_layout_text.h"

namespace uwbfuse::server::store {
namespace {

std::vector<drivers::AnchorPosition> read_anchors(Db& db) {
  std::vector<drivers::AnchorPosition> out;
  auto s = db.prepare("SELECT id, x, y, z FROM anchors ORDER BY rowid");
  while (s.step()) out.push_back({s.text(0), {s.f64(1), s.f64(2), s.f64(3)}});
  return out;
}

AnchorVersion version_of(Stmt& s) { return {s.i64(0), s.i64(1), s.text(2), layout_from_text(s.text(3))}; }

}  // namespace

std::optional<std::int64_t> SqliteStore::put_anchors(const std::vector<drivers::AnchorPosition>& anchors,
                                               const std::string& reason, std::int64_t ts_ms) {
  std::set<std::string> ids;
  for (const auto& a : anchors) {
    if (a.id.empty()) throw std::invalid_argument("anchor id must not be empty");
    if (!ids.insert(a.id).second) throw std::invalid_argument("duplicate anchor id " + a.id);
    if (!a.p.allFinite()) throw std::invalid_argument("anchor " + a.id + " has a non-finite position");
  }
  if (ts_ms == 0)
    ts_ms = server::os::wall_clock_ms();
  std::lock_guard lk(read_mu_);
  Transaction tx(*read_db_);
  const std::vector<drivers::AnchorPosition> before = read_anchors(*read_db_);
  std::optional<std::int64_t> kept;
  if (!before.empty() && !same_layout(before, anchors)) {
    auto v = read_db_->prepare("INSERT INTO anchor_versions (ts, reason, anchors) VALUES (?1, ?2, ?3)");
    v.bind(1, ts_ms).bind(2, std::string_view(reason)).bind(3, std::string_view(layout_text(before))).run();
    kept = read_db_->last_insert_id();
    auto prune = read_db_->prepare("DELETE FROM anchor_versions WHERE id <= ?1");
    prune.bind(1, *kept - kMaxAnchorVersions).run();
  }
  read_db_->exec("DELETE FROM anchors");
  auto s = read_db_->prepare("INSERT INTO anchors (id, x, y, z) VALUES (?1, ?2, ?3, ?4)");
  for (const auto& a : anchors) {
    s.bind(1, std::string_view(a.id)).bind(2, a.p.x()).bind(3, a.p.y()).bind(4, a.p.z()).run();
    s.reset();
  }
  tx.commit();
  return kept;
}

std::vector<drivers::AnchorPosition> SqliteStore::anchors() {
  std::lock_guard lk(read_mu_);
  return read_anchors(*read_db_);
}

std::vector<AnchorVersion> SqliteStore::anchor_versions() {
  std::vector<AnchorVersion> out;
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("SELECT id, ts, reason, anchors FROM anchor_versions ORDER BY id DESC LIMIT ?1");
  s.bind(1, static_cast<std::int64_t>(kMaxAnchorVersions));
  while (s.step()) out.push_back(version_of(s));
  return out;
}

std::optional<AnchorVersion> SqliteStore::anchor_version(std::int64_t id) {
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("SELECT id, ts, reason, anchors FROM anchor_versions WHERE id = ?1");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return version_of(s);
}

}  // namespace uwbfuse::server::store
