// PgStore: the site's tables written through the API one request at a time (anchors and their
// versions, reference points, arrivals, tokens, antenna delays, zones, the floor plan) and the
// zone events read back. As sqlite_store_*.cpp, on the read connection under its mutex, every
// value bound as a parameter.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

#include "server/os/wall_clock.h"
#include "server/store/anchor_layout_text.h"
#include "server/store/postgres/pg_store.h"
#include "server/store/token_query.h"
#include "server/store/zone_polygon_text.h"

namespace uwbfuse::server::store {
namespace {

using pg::Conn;
using pg::Stmt;

void check_point(const ReferencePoint& p) {
  if (!p.p.allFinite()) throw std::invalid_argument("reference point " + p.name + " has a non-finite position");
}

std::vector<drivers::AnchorPosition> read_anchors(Conn& c) {
  std::vector<drivers::AnchorPosition> out;
  auto s = c.prepare("SELECT id, x, y, z FROM anchors ORDER BY ord");
  while (s.step()) out.push_back({s.text(0), {s.f64(1), s.f64(2), s.f64(3)}});
  return out;
}

AnchorVersion version_of(const Stmt& s) { return {s.i64(0), s.i64(1), s.text(2), layout_from_text(s.text(3))}; }

}  // namespace

// ---- anchors -------------------------------------------------------------------------------------

std::optional<std::int64_t> PgStore::put_anchors(const std::vector<drivers::AnchorPosition>& anchors,
                                                 const std::string& reason, std::int64_t ts_ms) {
  std::set<std::string> ids;
  for (const auto& a : anchors) {
    if (a.id.empty()) throw std::invalid_argument("anchor id must not be empty");
    if (!ids.insert(a.id).second) throw std::invalid_argument("duplicate anchor id " + a.id);
    if (!a.p.allFinite()) throw std::invalid_argument("anchor " + a.id + " has a non-finite position");
  }
  if (ts_ms == 0) ts_ms = os::wall_clock_ms();
  return with_read([&](Conn& c) {
    pg::Transaction tx(c);
    // Instances replacing the set at once take turns, so each keeps the version it replaced.
    c.exec("LOCK TABLE anchors IN EXCLUSIVE MODE");
    const auto before = read_anchors(c);
    std::optional<std::int64_t> kept;
    if (!before.empty() && !same_layout(before, anchors)) {
      auto v = c.prepare("INSERT INTO anchor_versions (ts, reason, anchors) VALUES (?1, ?2, ?3) RETURNING id");
      v.bind(1, ts_ms).bind(2, std::string_view(reason)).bind(3, std::string_view(layout_text(before)));
      v.step();
      kept = v.i64(0);
      auto prune = c.prepare("DELETE FROM anchor_versions WHERE id <= ?1");
      prune.bind(1, *kept - kMaxAnchorVersions).run();
    }
    c.exec("DELETE FROM anchors");
    for (std::size_t k = 0; k < anchors.size(); ++k) {
      const auto& a = anchors[k];
      auto s = c.prepare("INSERT INTO anchors (id, x, y, z, ord) VALUES (?1, ?2, ?3, ?4, ?5)");
      s.bind(1, std::string_view(a.id)).bind(2, a.p.x()).bind(3, a.p.y()).bind(4, a.p.z())
          .bind(5, static_cast<std::int64_t>(k)).run();
    }
    tx.commit();
    return kept;
  });
}

std::vector<drivers::AnchorPosition> PgStore::anchors() {
  return with_read([&](Conn& c) { return read_anchors(c); });
}

std::vector<AnchorVersion> PgStore::anchor_versions() {
  return with_read([&](Conn& c) {
    std::vector<AnchorVersion> out;
    auto s = c.prepare("SELECT id, ts, reason, anchors FROM anchor_versions ORDER BY id DESC LIMIT ?1");
    s.bind(1, static_cast<std::int64_t>(kMaxAnchorVersions));
    while (s.step()) out.push_back(version_of(s));
    return out;
  });
}

std::optional<AnchorVersion> PgStore::anchor_version(std::int64_t id) {
  return with_read([&](Conn& c) -> std::optional<AnchorVersion> {
    auto s = c.prepare("SELECT id, ts, reason, anchors FROM anchor_versions WHERE id = ?1");
    s.bind(1, id);
    if (!s.step()) return std::nullopt;
    return version_of(s);
  });
}

// ---- reference points, arrivals ------------------------------------------------------------------

std::vector<std::int64_t> PgStore::put_reference_points(const std::vector<ReferencePoint>& points) {
  for (const auto& p : points) check_point(p);
  return with_read([&](Conn& c) {
    std::vector<std::int64_t> ids;
    pg::Transaction tx(c);
    c.exec("DELETE FROM reference_points");
    for (std::size_t i = 0; i < points.size(); ++i) {
      const auto id = static_cast<std::int64_t>(i + 1);
      const auto& p = points[i];
      auto s = c.prepare("INSERT INTO reference_points (id, name, x, y, z, ord) VALUES (?1, ?2, ?3, ?4, ?5, ?1)");
      s.bind(1, id).bind(2, std::string_view(p.name)).bind(3, p.p.x()).bind(4, p.p.y()).bind(5, p.p.z()).run();
      ids.push_back(id);
    }
    tx.commit();
    return ids;
  });
}

StoredReferencePoint PgStore::add_reference_point(const ReferencePoint& point) {
  check_point(point);
  return with_read([&](Conn& c) {
    pg::Transaction tx(c);
    c.exec("LOCK TABLE reference_points IN EXCLUSIVE MODE");  // max + 1 from two instances at once
    auto next = c.prepare("SELECT COALESCE(MAX(id), 0) + 1, COALESCE(MAX(ord), 0) + 1 FROM reference_points");
    next.step();
    const std::int64_t id = next.i64(0), ord = next.i64(1);
    auto s = c.prepare("INSERT INTO reference_points (id, name, x, y, z, ord) VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
    s.bind(1, id).bind(2, std::string_view(point.name)).bind(3, point.p.x()).bind(4, point.p.y())
        .bind(5, point.p.z()).bind(6, ord).run();
    tx.commit();
    return StoredReferencePoint{id, point};
  });
}

bool PgStore::update_reference_point(std::int64_t id, const ReferencePoint& point) {
  check_point(point);
  return with_read([&](Conn& c) {
    auto s = c.prepare("UPDATE reference_points SET name = ?2, x = ?3, y = ?4, z = ?5 WHERE id = ?1");
    s.bind(1, id).bind(2, std::string_view(point.name)).bind(3, point.p.x()).bind(4, point.p.y())
        .bind(5, point.p.z()).run();
    return s.changes() == 1;
  });
}

bool PgStore::delete_reference_point(std::int64_t id) {
  return with_read([&](Conn& c) {
    auto s = c.prepare("DELETE FROM reference_points WHERE id = ?1");
    s.bind(1, id).run();
    return s.changes() == 1;
  });
}

std::optional<StoredReferencePoint> PgStore::reference_point(std::int64_t id) {
  return with_read([&](Conn& c) -> std::optional<StoredReferencePoint> {
    auto s = c.prepare("SELECT id, name, x, y, z FROM reference_points WHERE id = ?1");
    s.bind(1, id);
    if (!s.step()) return std::nullopt;
    return StoredReferencePoint{s.i64(0), {s.text(1), {s.f64(2), s.f64(3), s.f64(4)}}};
  });
}

ArrivalRecord PgStore::add_arrival(std::int64_t run, const std::string& tag, std::int64_t ref_point,
                                   std::optional<double> t, std::int64_t ts_ms) {
  return with_read([&](Conn& c) {
    auto s = c.prepare("INSERT INTO arrivals (run, tag, ref_point, t, ts) VALUES (?1, ?2, ?3, ?4, ?5) RETURNING id");
    s.bind(1, run).bind(2, std::string_view(tag)).bind(3, ref_point).bind(5, ts_ms);
    if (t) s.bind(4, *t); else s.bind_null(4);
    s.step();
    return ArrivalRecord{s.i64(0), run, tag, ref_point, t, ts_ms};
  });
}

std::vector<ArrivalRecord> PgStore::arrivals(std::int64_t run, int max_rows) {
  return with_read([&](Conn& c) {
    std::vector<ArrivalRecord> out;
    auto s = c.prepare(
        "SELECT * FROM (SELECT id, run, tag, ref_point, t, ts FROM arrivals WHERE run = ?1 ORDER BY id DESC LIMIT ?2) "
        "AS a ORDER BY id");
    s.bind(1, run).bind(2, std::max(max_rows, 0));
    while (s.step())
      out.push_back({s.i64(0), s.i64(1), s.text(2), s.i64(3),
                     s.is_null(4) ? std::nullopt : std::optional<double>(s.f64(4)), s.i64(5)});
    return out;
  });
}

// ---- tokens, antenna delays ----------------------------------------------------------------------

std::int64_t PgStore::add_token(const std::string& name, const std::string& role, const std::string& hash_hex,
                                std::int64_t created_ts_ms) {
  if (role != "read" && role != "admin") throw std::invalid_argument("token role must be 'read' or 'admin'");
  if (hash_hex.size() != 64) throw std::invalid_argument("token hash must be 64 hex digits (SHA-256)");
  return with_read([&](Conn& c) {
    auto s = c.prepare("INSERT INTO api_tokens (name, role, hash, created_ts) VALUES (?1, ?2, ?3, ?4) RETURNING id");
    s.bind(1, std::string_view(name)).bind(2, std::string_view(role)).bind(3, std::string_view(hash_hex))
        .bind(4, created_ts_ms);
    s.step();
    return s.i64(0);
  });
}

bool PgStore::revoke_token(std::int64_t id) {
  return with_read([&](Conn& c) {
    auto s = c.prepare("UPDATE api_tokens SET revoked = 1 WHERE id = ?1 AND revoked = 0");
    s.bind(1, id).run();
    return s.changes() == 1;
  });
}

void PgStore::touch_token(std::int64_t id, std::int64_t used_ts_ms) {
  try {
    with_read([&](Conn& c) {
      auto s = c.prepare("UPDATE api_tokens SET last_used_ts = ?2 WHERE id = ?1");
      s.bind(1, id).bind(2, used_ts_ms).run();
    });
  } catch (const std::exception&) {
    // Best effort, as on SQLite: `last used` must not turn authenticated requests into errors.
  }
}

std::vector<TokenRecord> PgStore::tokens(bool active_only, int max_rows) {
  return with_read([&](Conn& c) {
    std::vector<TokenRecord> out;
    auto s = c.prepare(kTokensSql);
    s.bind(1, active_only ? 1 : 0).bind(2, std::max(max_rows, 0));
    while (s.step()) out.push_back(read_token_row(s));
    return out;
  });
}

std::optional<TokenRecord> PgStore::token_by_hash(const std::string& hash_hex) {
  return with_read([&](Conn& c) -> std::optional<TokenRecord> {
    auto s = c.prepare(kTokenByHashSql);
    s.bind(1, std::string_view(hash_hex));
    if (!s.step()) return std::nullopt;
    return read_token_row(s);
  });
}

void PgStore::put_antenna_delays(const std::vector<AntennaDelayRecord>& delays) {
  for (const auto& d : delays) {
    if (d.kind != "anchor" && d.kind != "tag") throw std::invalid_argument("antenna delay kind must be anchor or tag, got " + d.kind);
    if (d.id.empty()) throw std::invalid_argument("antenna delay device id must not be empty");
    if (!std::isfinite(d.delta_m) || !std::isfinite(d.sigma_m) || d.sigma_m < 0)
      throw std::invalid_argument("antenna delay of " + d.id + " is not a finite delta with a sigma >= 0");
  }
  with_read([&](Conn& c) {
    pg::Transaction tx(c);
    for (const auto& d : delays) {
      auto s = c.prepare(
          "INSERT INTO antenna_delays (kind, id, delta_m, sigma_m, source, updated_ts) VALUES (?1, ?2, ?3, ?4, ?5, ?6) "
          "ON CONFLICT (kind, id) DO UPDATE SET delta_m = excluded.delta_m, sigma_m = excluded.sigma_m, "
          "source = excluded.source, updated_ts = excluded.updated_ts");
      s.bind(1, std::string_view(d.kind)).bind(2, std::string_view(d.id)).bind(3, d.delta_m).bind(4, d.sigma_m)
          .bind(5, std::string_view(d.source)).bind(6, d.updated_ts).run();
    }
    tx.commit();
  });
}

std::vector<AntennaDelayRecord> PgStore::antenna_delays() {
  return with_read([&](Conn& c) {
    std::vector<AntennaDelayRecord> out;
    auto s = c.prepare("SELECT kind, id, delta_m, sigma_m, source, updated_ts FROM antenna_delays ORDER BY kind, id");
    while (s.step()) out.push_back({s.text(0), s.text(1), s.f64(2), s.f64(3), s.text(4), s.i64(5)});
    return out;
  });
}

// ---- zones ---------------------------------------------------------------------------------------

void PgStore::put_zones(const zones::ZoneSet& set) {
  with_read([&](Conn& c) {
    pg::Transaction tx(c);
    c.exec("DELETE FROM zones");
    for (std::size_t i = 0; i < set.zones.size(); ++i) {
      const auto& z = set.zones[i];
      auto ins = c.prepare("INSERT INTO zones (id, name, polygon, z_min, z_max, ord) VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
      ins.bind(1, std::string_view(z.id)).bind(2, std::string_view(z.name))
          .bind(3, std::string_view(polygon_text(z.polygon))).bind(6, static_cast<std::int64_t>(i));
      if (z.z_min) ins.bind(4, *z.z_min); else ins.bind_null(4);
      if (z.z_max) ins.bind(5, *z.z_max); else ins.bind_null(5);
      ins.run();
    }
    auto opt = c.prepare(
        "INSERT INTO zone_options (id, dwell_s) VALUES (1, ?1) ON CONFLICT (id) DO UPDATE SET dwell_s = excluded.dwell_s");
    opt.bind(1, set.dwell_s).run();
    tx.commit();
  });
}

zones::ZoneSet PgStore::zones() {
  return with_read([&](Conn& c) {
    zones::ZoneSet set;
    auto s = c.prepare("SELECT id, name, polygon, z_min, z_max FROM zones ORDER BY ord, id");
    while (s.step()) {
      zones::Zone z{s.text(0), s.text(1), polygon_from_text(s.text(2)), std::nullopt, std::nullopt};
      if (!s.is_null(3)) z.z_min = s.f64(3);
      if (!s.is_null(4)) z.z_max = s.f64(4);
      set.zones.push_back(std::move(z));
    }
    auto o = c.prepare("SELECT dwell_s FROM zone_options WHERE id = 1");
    if (o.step()) set.dwell_s = o.f64(0);
    return set;
  });
}

ZoneEventPage PgStore::zone_events_page(const ZoneEventFilter& f, std::optional<FixKey> after, int limit) {
  limit = std::max(limit, 1);
  // Only the filters given are in the statement: PostgreSQL plans it with exactly those.
  std::string sql = "SELECT id, run, tag, zone, event, t, ts FROM zone_events WHERE TRUE";
  if (f.tag) sql += " AND tag = ?1";
  if (f.zone) sql += " AND zone = ?2";
  if (f.from_ts) sql += " AND ts >= ?3";
  if (f.to_ts) sql += " AND ts <= ?4";
  if (after) sql += " AND (ts, id) > (?5, ?6)";
  sql += " ORDER BY ts, id LIMIT ?7";
  return with_read([&](Conn& c) {
    ZoneEventPage page;
    auto s = c.prepare(sql);
    if (f.tag) s.bind(1, std::string_view(*f.tag));
    if (f.zone) s.bind(2, std::string_view(*f.zone));
    if (f.from_ts) s.bind(3, *f.from_ts);
    if (f.to_ts) s.bind(4, *f.to_ts);
    if (after) s.bind(5, after->ts).bind(6, after->id);
    s.bind(7, static_cast<std::int64_t>(limit) + 1);
    while (s.step()) {
      StoredZoneEvent e;
      e.id = s.i64(0);
      e.event = {s.i64(1), s.text(2), s.text(3), s.view(4) == "enter", s.f64(5), s.i64(6)};
      page.events.push_back(std::move(e));
    }
    if (static_cast<int>(page.events.size()) > limit) {
      page.events.pop_back();
      page.next = page.events.back().key();
    }
    return page;
  });
}

// ---- floor plan ----------------------------------------------------------------------------------

void PgStore::put_floorplan(const FloorplanImage& image) {
  if (image.bytes.empty()) throw std::invalid_argument("floor plan image must not be empty");
  with_read([&](Conn& c) {
    auto s = c.prepare(
        "INSERT INTO floorplan (id, media_type, image, sha256, updated_ts) VALUES (1, ?1, ?2, ?3, ?4) "
        "ON CONFLICT (id) DO UPDATE SET media_type = excluded.media_type, image = excluded.image, "
        "sha256 = excluded.sha256, updated_ts = excluded.updated_ts");
    s.bind(1, std::string_view(image.media_type)).bind_blob(2, image.bytes).bind(3, std::string_view(image.sha256))
        .bind(4, image.updated_ts).run();
  });
}

void PgStore::put_floorplan_placement(const FloorplanPlacement& p) {
  if (!std::isfinite(p.origin_x) || !std::isfinite(p.origin_y) || !std::isfinite(p.rotation_deg) ||
      !std::isfinite(p.metres_per_pixel) || p.metres_per_pixel <= 0)
    throw std::invalid_argument("floor plan placement needs finite numbers and metres_per_pixel > 0");
  with_read([&](Conn& c) {
    auto s = c.prepare(
        "INSERT INTO floorplan_placement (id, origin_x, origin_y, metres_per_pixel, rotation_deg, updated_ts) "
        "VALUES (1, ?1, ?2, ?3, ?4, ?5) ON CONFLICT (id) DO UPDATE SET origin_x = excluded.origin_x, "
        "origin_y = excluded.origin_y, metres_per_pixel = excluded.metres_per_pixel, "
        "rotation_deg = excluded.rotation_deg, updated_ts = excluded.updated_ts");
    s.bind(1, p.origin_x).bind(2, p.origin_y).bind(3, p.metres_per_pixel).bind(4, p.rotation_deg)
        .bind(5, p.updated_ts.value_or(0)).run();
  });
}

std::optional<FloorplanImage> PgStore::floorplan() {
  return with_read([&](Conn& c) -> std::optional<FloorplanImage> {
    auto s = c.prepare("SELECT media_type, image, sha256, updated_ts FROM floorplan WHERE id = 1");
    if (!s.step()) return std::nullopt;
    return FloorplanImage{s.text(0), s.blob(1), s.text(2), s.i64(3)};
  });
}

std::optional<FloorplanInfo> PgStore::floorplan_info() {
  return with_read([&](Conn& c) -> std::optional<FloorplanInfo> {
    auto s = c.prepare("SELECT media_type, length(image), sha256, updated_ts FROM floorplan WHERE id = 1");
    if (!s.step()) return std::nullopt;
    return FloorplanInfo{s.text(0), s.i64(1), s.text(2), s.i64(3)};
  });
}

FloorplanPlacement PgStore::floorplan_placement() {
  return with_read([&](Conn& c) -> FloorplanPlacement {
    auto s = c.prepare(
        "SELECT origin_x, origin_y, metres_per_pixel, rotation_deg, updated_ts FROM floorplan_placement WHERE id = 1");
    if (!s.step()) return {};
    return FloorplanPlacement{s.f64(0), s.f64(1), s.f64(2), s.f64(3), s.i64(4)};
  });
}

}  // namespace uwbfuse::server::store
