// Store: the zone set (synchronous, on the read connection under its mutex, one transaction) and
// the zone events (queued for the batched writer like fixes; read in keyset pages).
#include <algorithm>
#include <chrono>
#include <cmath>

#include "server/store/sqlite_store.h"
#include "server/store/zone_polygon_text.h"

namespace uwbfuse::server::store {

void SqliteStore::put_zones(const zones::ZoneSet& set) {
  std::lock_guard lk(read_mu_);
  Transaction tx(*read_db_);
  read_db_->exec("DELETE FROM zones");
  auto ins = read_db_->prepare("INSERT INTO zones (id, name, polygon, z_min, z_max, ord) VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
  for (std::size_t i = 0; i < set.zones.size(); ++i) {
    const auto& z = set.zones[i];
    ins.bind(1, std::string_view(z.id)).bind(2, std::string_view(z.name)).bind(3, std::string_view(polygon_text(z.polygon)))
        .bind(6, static_cast<std::int64_t>(i));
    if (z.z_min) ins.bind(4, *z.z_min);
    if (z.z_max) ins.bind(5, *z.z_max);
    ins.run();
    ins.reset();
  }
  auto opt = read_db_->prepare(
      "INSERT INTO zone_options (id, dwell_s) VALUES (1, ?1) ON CONFLICT (id) DO UPDATE SET dwell_s = excluded.dwell_s");
  opt.bind(1, set.dwell_s).run();
  tx.commit();
}

zones::ZoneSet SqliteStore::zones() {
  zones::ZoneSet set;
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare("SELECT id, name, polygon, z_min, z_max FROM zones ORDER BY ord, id");
  while (s.step()) {
    zones::Zone z{s.text(0), s.text(1), polygon_from_text(s.text(2)), std::nullopt, std::nullopt};
    if (!s.is_null(3)) z.z_min = s.f64(3);
    if (!s.is_null(4)) z.z_max = s.f64(4);
    set.zones.push_back(std::move(z));
  }
  auto o = read_db_->prepare("SELECT dwell_s FROM zone_options WHERE id = 1");
  if (o.step()) set.dwell_s = o.f64(0);
  return set;
}

ZoneEventPage SqliteStore::zone_events_page(const ZoneEventFilter& f, std::optional<FixKey> after, int limit) {
  limit = std::max(limit, 1);
  // Unset filters bind NULL and match everything; the (ts, id) row value keeps the scan on an index range.
  std::string sql =
      "SELECT id, run, tag, zone, event, t, ts FROM zone_events WHERE (?1 IS NULL OR tag = ?1) AND "
      "(?2 IS NULL OR zone = ?2) AND (?3 IS NULL OR ts >= ?3) AND (?4 IS NULL OR ts <= ?4)";
  if (after) sql += " AND (ts, id) > (?5, ?6)";
  sql += " ORDER BY ts, id LIMIT ?7";
  ZoneEventPage page;
  std::lock_guard lk(read_mu_);
  auto s = read_db_->prepare(sql);
  if (f.tag) s.bind(1, std::string_view(*f.tag));
  if (f.zone) s.bind(2, std::string_view(*f.zone));
  if (f.from_ts) s.bind(3, *f.from_ts);
  if (f.to_ts) s.bind(4, *f.to_ts);
  if (after) s.bind(5, after->ts).bind(6, after->id);
  // One row more than asked tells whether another page follows.
  s.bind(7, static_cast<std::int64_t>(limit) + 1);
  while (s.step()) {
    StoredZoneEvent e;
    e.id = s.i64(0);
    e.event = {s.i64(1), s.text(2), s.text(3), s.text(4) == "enter", s.f64(5), s.i64(6)};
    page.events.push_back(std::move(e));
  }
  if (static_cast<int>(page.events.size()) > limit) {
    page.events.pop_back();
    page.next = page.events.back().key();
  }
  return page;
}

}  // namespace uwbfuse::server::store
