// PgStore against SqliteStore: the same writes through both, then every read compared (doubles
// bit for bit, CSV exports byte for byte). The SQLite store is the reference its own tests pin
// down; here PostgreSQL must give the same answers. Then what only PostgreSQL does: two
// instances on one database, retention by rows with ids from two writers, the URI's password.
// Needs the throw-away cluster of the ctest fixture (pg_cluster.py start DIR: DIR/uri, named by
// UWBFUSE_TEST_PG_DIR); each test case makes a database of its own.
#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>
#include <random>
#include <set>
#include <thread>

#include "server/store/anchor_layout_text.h"
#include "server/store/postgres/pg_conn.h"
#include "server/store/postgres/pg_store.h"
#include "store_test_util.h"

using namespace uwbfuse;
using namespace uwbfuse::server::store;

namespace {

std::string base_uri() {
  const char* dir = std::getenv("UWBFUSE_TEST_PG_DIR");
  if (!dir) FAIL("UWBFUSE_TEST_PG_DIR is not set: run through ctest (its fixture starts the cluster)");
  std::ifstream in(std::string(dir) + "/uri");
  std::string uri;
  std::getline(in, uri);
  if (uri.empty()) FAIL(std::string("no cluster URI in ") + dir + "/uri: did the fixture server.store.pg_start fail?");
  return uri;
}

// A fresh database on the cluster; its URI.
std::string fresh_database() {
  static std::atomic<int> n{0};
  const std::string base = base_uri();
  const std::string name = "t" + std::to_string(::getpid()) + "_" + std::to_string(++n);
  pg::Conn admin(base);
  admin.exec(("DROP DATABASE IF EXISTS " + name).c_str());
  admin.exec(("CREATE DATABASE " + name).c_str());
  return base.substr(0, base.rfind('/') + 1) + name;
}

StoreOptions pg_options(const std::string& uri) {
  StoreOptions o;
  o.path = uri;
  o.migrations_dir = test::migrations_dir();
  return o;
}

bool same_double(double a, double b) { return (std::isnan(a) && std::isnan(b)) || std::memcmp(&a, &b, sizeof a) == 0; }

void check_same_fix(const StoredFix& a, const StoredFix& b) {
  INFO("fix id " << a.id << " / " << b.id << " tag " << a.fix.tag);
  CHECK(a.id == b.id);
  CHECK(a.fix.run_id == b.fix.run_id);
  CHECK(a.fix.tag == b.fix.tag);
  CHECK(a.fix.source == b.fix.source);
  CHECK(a.fix.ts_ms == b.fix.ts_ms);
  CHECK(a.fix.ref_point == b.fix.ref_point);
  CHECK(a.fix.quality == b.fix.quality);
  const double va[] = {a.fix.t, a.fix.p.x(), a.fix.p.y(), a.fix.p.z(), a.fix.sxx, a.fix.syy, a.fix.szz, a.fix.sxy,
                       a.fix.v.x(), a.fix.v.y(), a.fix.v.z(), a.fix.err};
  const double vb[] = {b.fix.t, b.fix.p.x(), b.fix.p.y(), b.fix.p.z(), b.fix.sxx, b.fix.syy, b.fix.szz, b.fix.sxy,
                       b.fix.v.x(), b.fix.v.y(), b.fix.v.z(), b.fix.err};
  for (int k = 0; k < 12; ++k) {
    INFO("value " << k << ": " << va[k] << " / " << vb[k]);
    CHECK(same_double(va[k], vb[k]));
  }
}

std::vector<StoredFix> all_pages(Store& s, const FixFilter& f, int limit) {
  std::vector<StoredFix> out;
  std::optional<FixKey> after;
  for (int pages = 0; pages < 100000; ++pages) {
    auto page = s.fixes_page(f, after, limit);
    out.insert(out.end(), page.fixes.begin(), page.fixes.end());
    if (!page.next) break;
    after = page.next;
  }
  return out;
}

std::string csv_of(Store& s, const FixFilter& f) {
  auto cursor = s.open_fixes_csv(f, std::nullopt, 37);
  REQUIRE(cursor);
  std::string out;
  while (cursor->next(out)) {
  }
  return out;
}

// The same mixed writes into any store: tags and lines that need escaping in COPY, NaN and
// infinite values, every quality, fixes on and off reference points.
void write_site_and_rows(Store& s, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  const std::int64_t run = s.begin_run("walk \"3\", café", 1'700'000'000'000, R"({"speed":5})");
  s.put_anchors({{"A0", {0, 0, 2.5}}, {"A1", {6, 0, 2.5}}, {"A2", {6, 5, 2.4}}}, "start", 1'700'000'000'100);
  s.put_anchors({{"A0", {0, 0, 2.5}}, {"A1", {6.1, 0, 2.5}}, {"A2", {6, 5, 2.4}}}, "PUT /api/v1/anchors", 1'700'000'000'200);
  s.put_reference_points({{"P1", {1, 1, 0}}, {"P2", {2, 1, 0}}});
  const auto p3 = s.add_reference_point({"door, left", {3, 4, 0.5}});
  s.update_reference_point(p3.id, {"door (left)", {3, 4.25, 0.5}});
  s.delete_reference_point(2);
  s.add_arrival(run, "T0", 1, 12.5, 1'700'000'000'300);
  s.add_arrival(run, "T0", p3.id, std::nullopt, 1'700'000'000'400);
  const auto tok = s.add_token("ci", "read", std::string(64, 'a'), 1'700'000'000'500);
  s.add_token("ops", "admin", std::string(64, 'b'), 1'700'000'000'600);
  s.touch_token(tok, 1'700'000'000'700);
  s.revoke_token(tok);
  s.put_antenna_delays({{"anchor", "A0", 0.012, 0.002, "test", 1'700'000'000'800}, {"tag", "T0", -0.01, 0, "test", 1}});
  s.put_antenna_delays({{"anchor", "A0", 0.015, 0.001, "again", 1'700'000'000'900}});
  zones::ZoneSet zs;
  zs.dwell_s = 2.5;
  zs.zones.push_back({"dock", "Loading dock", {{0, 0}, {2, 0}, {2, 1.5}}, std::nullopt, 2.0});
  zs.zones.push_back({"aisle-1", "Aisle 1", {{3, 0}, {4, 0}, {4, 5}, {3, 5}}, 0.0, std::nullopt});
  s.put_zones(zs);
  std::string png = "\x89PNG\r\n\x1a\n";
  for (int k = 0; k < 3000; ++k) png += static_cast<char>(rng() & 0xff);  // NUL bytes included
  s.put_floorplan({"image/png", png, std::string(64, 'c'), 1'700'000'001'000});
  s.put_floorplan_placement({-1.5, 7.25, 0.0125, 90.0, 1'700'000'001'100});

  const char* tags[] = {"T0", "T1", "tag, \"quoted\"", "tab\there", "back\\slash", "=SUM(A1)", "ü-tag"};
  const fusion::FixQuality qualities[] = {fusion::FixQuality::Ok, fusion::FixQuality::Degraded, fusion::FixQuality::Reinit};
  for (int i = 0; i < 900; ++i) {
    server::FixRecord f = test::make_fix(run, tags[i % 7], i % 2 ? fusion::FixSource::Fused : fusion::FixSource::Uwb,
                                 0.1 * i + 1e-13 * i, 1'700'000'002'000 + 100 * (i / 3));
    f.p = {u(rng), u(rng), i % 11 == 0 ? std::numeric_limits<double>::quiet_NaN() : u(rng) / 1e7};
    f.sxx = std::ldexp(u(rng), -40);
    f.syy = 1.0 / 3.0;
    f.szz = i % 13 == 0 ? std::numeric_limits<double>::infinity() : 2.5e-5;
    f.sxy = -0.0;
    f.v = {u(rng), 0.0, 1e300};
    f.ref_point = i % 5 == 0 ? -1 : (i % 5 == 1 ? 0 : 1);
    f.err = i % 4 == 0 ? std::numeric_limits<double>::quiet_NaN() : std::abs(u(rng)) / 100;
    f.quality = qualities[i % 3];
    s.submit(f);
    if (i % 10 == 0)
      s.submit_measurement(run, f.t, "range", tags[i % 7],
                           R"({"type":"range","t":)" + std::to_string(f.t) + R"(,"note":"a\tb\\c"})" +
                               (i % 20 == 0 ? std::string("\n{\"type\":\"imu\"}") : std::string()));
    if (i % 100 == 0)
      s.submit_zone_event(zones::ZoneEvent{run, tags[i % 7], i % 200 ? "dock" : "aisle-1", i % 200 == 0, f.t, f.ts_ms});
  }
  s.flush();
  s.end_run(run, 1'700'000'009'000);
}

}  // namespace

TEST_CASE("PostgreSQL answers every read as the SQLite store does for the same writes", "[store.postgres]") {
  test::TempDir dir;
  SqliteStore lite(test::options_for(dir));
  PgStore pg(pg_options(fresh_database()));
  CHECK(pg.schema_version() == 1);
  write_site_and_rows(lite, 7);
  write_site_and_rows(pg, 7);

  const auto cl = lite.counters(), cp = pg.counters();
  CHECK(cp.engine == "postgresql");
  CHECK(cl.engine == "sqlite");
  CHECK(cp.written_fixes == 900);
  CHECK(cp.written_fixes == cl.written_fixes);
  CHECK(cp.written_measurements == cl.written_measurements);
  CHECK(cp.written_zone_events == cl.written_zone_events);
  CHECK(cp.dropped_rows == 0);
  CHECK(cp.state == "ok");

  std::vector<FixFilter> filters(6);
  filters[1].tag = "tag, \"quoted\"";
  filters[2].source = fusion::FixSource::Fused;
  filters[3].run = 1;
  filters[3].from_ts = 1'700'000'005'000;
  filters[3].to_ts = 1'700'000'020'000;
  filters[4].tag = "T1";
  filters[4].source = fusion::FixSource::Uwb;
  filters[5].tag = "nobody";
  for (std::size_t k = 0; k < filters.size(); ++k) {
    INFO("filter " << k);
    const auto a = all_pages(lite, filters[k], 7), b = all_pages(pg, filters[k], 7);
    REQUIRE(a.size() == b.size());
    for (std::size_t i = 0; i < a.size(); ++i) check_same_fix(a[i], b[i]);
    CHECK(csv_of(lite, filters[k]) == csv_of(pg, filters[k]));
  }
  CHECK(all_pages(pg, {}, 1000).size() == 900);

  const auto la = lite.last_fixes(), lb = pg.last_fixes();
  REQUIRE(la.size() == lb.size());
  for (std::size_t i = 0; i < la.size(); ++i) check_same_fix(la[i], lb[i]);

  const auto sa = lite.stats(1), sb = pg.stats(1);
  REQUIRE(sa.size() == sb.size());
  REQUIRE(!sa.empty());
  for (std::size_t i = 0; i < sa.size(); ++i) {
    CHECK(sa[i].ref_point == sb[i].ref_point);
    CHECK(sa[i].source == sb[i].source);
    CHECK(sa[i].summary.n == sb[i].summary.n);
    CHECK(same_double(sa[i].summary.rmse, sb[i].summary.rmse));
    CHECK(same_double(sa[i].summary.cep95, sb[i].summary.cep95));
  }

  const auto ra = lite.runs(), rb = pg.runs();
  REQUIRE(ra.size() == 1);
  REQUIRE(rb.size() == 1);
  CHECK(rb[0].id == ra[0].id);
  CHECK(rb[0].name == ra[0].name);
  CHECK(rb[0].config == ra[0].config);
  CHECK(rb[0].stopped_ts == ra[0].stopped_ts);
  CHECK(pg.latest_run() == lite.latest_run());
  CHECK(!pg.run(99));

  CHECK(same_layout(pg.anchors(), lite.anchors()));
  CHECK(pg.anchors().size() == 3);
  const auto va = lite.anchor_versions(), vb = pg.anchor_versions();
  REQUIRE(vb.size() == 1);
  CHECK(same_layout(vb[0].anchors, va[0].anchors));
  CHECK(vb[0].reason == va[0].reason);
  CHECK(same_layout(pg.anchor_version(vb[0].id)->anchors, va[0].anchors));

  const auto pa = lite.reference_points(), pb = pg.reference_points();
  REQUIRE(pa.size() == pb.size());
  for (std::size_t i = 0; i < pa.size(); ++i) {
    CHECK(pa[i].id == pb[i].id);
    CHECK(pa[i].point.name == pb[i].point.name);
    CHECK(pa[i].point.p == pb[i].point.p);
  }
  const auto aa = lite.arrivals(1), ab = pg.arrivals(1);
  REQUIRE(ab.size() == 2);
  CHECK(ab[0].t == aa[0].t);
  CHECK(!ab[1].t);
  CHECK(ab[1].ref_point == aa[1].ref_point);

  const auto ta = lite.tokens(), tb = pg.tokens();
  REQUIRE(tb.size() == 2);
  CHECK(tb[0].revoked);
  CHECK(tb[0].last_used_ts == ta[0].last_used_ts);
  CHECK(pg.tokens(true).size() == 1);
  for (const auto& hash : {std::string(64, 'a'), std::string(64, 'b'), std::string(64, 'c')}) {
    const auto la = lite.token_by_hash(hash), lb = pg.token_by_hash(hash);
    REQUIRE(la.has_value() == lb.has_value());
    if (!la) continue;
    CHECK(lb->id == la->id);
    CHECK(lb->role == la->role);
    CHECK(lb->revoked == la->revoked);
    CHECK(lb->last_used_ts == la->last_used_ts);
  }
  CHECK(pg.token_by_hash(std::string(64, 'a'))->revoked);

  const auto da = lite.antenna_delays(), db = pg.antenna_delays();
  REQUIRE(db.size() == 2);
  for (std::size_t i = 0; i < da.size(); ++i) {
    CHECK(db[i].kind == da[i].kind);
    CHECK(db[i].id == da[i].id);
    CHECK(db[i].delta_m == da[i].delta_m);
    CHECK(db[i].source == da[i].source);
  }
  CHECK(db[0].delta_m == 0.015);

  const auto za = lite.zones(), zb = pg.zones();
  CHECK(zb.dwell_s == za.dwell_s);
  CHECK(zb.zones == za.zones);
  std::optional<FixKey> after;
  std::vector<StoredZoneEvent> ea, eb;
  for (;;) {
    auto page = pg.zone_events_page({}, after, 3);
    eb.insert(eb.end(), page.events.begin(), page.events.end());
    if (!page.next) break;
    after = page.next;
  }
  ea = lite.zone_events_page({}, std::nullopt, 1000).events;
  REQUIRE(eb.size() == ea.size());
  REQUIRE(eb.size() == 9);
  for (std::size_t i = 0; i < ea.size(); ++i) {
    CHECK(eb[i].id == ea[i].id);
    CHECK(eb[i].event.tag == ea[i].event.tag);
    CHECK(eb[i].event.enter == ea[i].event.enter);
    CHECK(eb[i].event.t == ea[i].event.t);
  }
  ZoneEventFilter zf;
  zf.zone = "aisle-1";
  CHECK(pg.zone_events_page(zf, std::nullopt, 100).events.size() == lite.zone_events_page(zf, std::nullopt, 100).events.size());

  const auto fa = lite.floorplan(), fb = pg.floorplan();
  REQUIRE(fb);
  CHECK(fb->bytes == fa->bytes);
  CHECK(fb->bytes.find('\0') != std::string::npos);
  CHECK(pg.floorplan_info()->bytes == static_cast<std::int64_t>(fa->bytes.size()));
  CHECK(pg.floorplan_placement().metres_per_pixel == 0.0125);
  CHECK(pg.floorplan_placement().updated_ts == lite.floorplan_placement().updated_ts);

  std::vector<std::string> lines_a, lines_b;
  CHECK(lite.for_each_recording_line(1, [&](std::string_view l) { lines_a.emplace_back(l); }) ==
        pg.for_each_recording_line(1, [&](std::string_view l) { lines_b.emplace_back(l); }));
  CHECK(lines_b == lines_a);
  CHECK(lines_b.size() == 90);
}

TEST_CASE("two PostgreSQL stores on one database: one schema, distinct runs, every fix seen by both", "[store.postgres]") {
  const std::string uri = fresh_database();
  std::unique_ptr<PgStore> a, b;
  std::thread ta([&] { a = std::make_unique<PgStore>(pg_options(uri)); });
  std::thread tb([&] { b = std::make_unique<PgStore>(pg_options(uri)); });
  ta.join();
  tb.join();
  REQUIRE(a);
  REQUIRE(b);
  CHECK(a->schema_version() == 1);
  CHECK(b->schema_version() == 1);
  const auto ra = a->begin_run("shard 0/2", 1, "{}"), rb = b->begin_run("shard 1/2", 2, "{}");
  CHECK(ra != rb);
  for (int i = 0; i < 500; ++i) {
    a->submit(test::make_fix(ra, "T0", fusion::FixSource::Fused, 0.01 * i, 1000 + i));
    b->submit(test::make_fix(rb, "T1", fusion::FixSource::Fused, 0.01 * i, 1000 + i));
  }
  a->flush();
  b->flush();
  for (Store* s : {static_cast<Store*>(a.get()), static_cast<Store*>(b.get())}) {
    const auto all = all_pages(*s, {}, 333);
    REQUIRE(all.size() == 1000);
    std::set<std::int64_t> ids;
    for (const auto& f : all) ids.insert(f.id);
    CHECK(ids.size() == 1000);
    CHECK(s->runs().size() == 2);
    FixFilter t1;
    t1.tag = "T1";
    const auto mine = all_pages(*s, t1, 1000);
    CHECK(mine.size() == 500);
    CHECK(std::all_of(mine.begin(), mine.end(), [&](const StoredFix& f) { return f.fix.run_id == rb; }));
  }
}

TEST_CASE("PostgreSQL retention keeps the newest rows of two writers", "[store.postgres]") {
  const std::string uri = fresh_database();
  auto o = pg_options(uri);
  o.retention.fixes.max_rows = 300;
  o.retention.interval_ms = 10;
  o.retention.batch_rows = 100;
  PgStore a(o), b(pg_options(uri));
  const auto run = a.begin_run("r", 1, "{}");
  for (int i = 0; i < 400; ++i) {
    a.submit(test::make_fix(run, "T0", fusion::FixSource::Uwb, i, 2 * i));
    b.submit(test::make_fix(run, "T1", fusion::FixSource::Uwb, i, 2 * i + 1));
  }
  a.flush();
  b.flush();
  std::size_t left = 0;
  for (int k = 0; k < 200; ++k) {
    left = all_pages(a, {}, 1000).size();
    if (left <= 300) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  CHECK(left == 300);
  // The newest rows are the last stored (ids in commit order, as on SQLite): ids 501..800, not
  // dense per writer (each writer's batches took their ids as they committed).
  std::set<std::int64_t> ids;
  for (const auto& f : all_pages(a, {}, 1000)) ids.insert(f.id);
  CHECK(*ids.begin() == 501);
  CHECK(*ids.rbegin() == 800);
  CHECK(a.counters().retention_counters.pruned_fixes == 500);
}

TEST_CASE("a PostgreSQL URI's password stays out of path(), errors and health", "[store.postgres]") {
  CHECK(pg::redact_uri("postgresql://u:secret@h:5432/db") == "postgresql://u:***@h:5432/db");
  CHECK(pg::redact_uri("postgresql://h/db?user=u&password=secret&sslmode=require") ==
        "postgresql://h/db?user=u&password=***&sslmode=require");
  CHECK(pg::redact_uri("postgresql://u@h/db") == "postgresql://u@h/db");
  CHECK(pg::is_postgres_uri("postgres://h/db"));
  CHECK(!pg::is_postgres_uri("data/postgresql.db"));
  // Nothing listens on port 1: the refusal names the redacted URI and what to do.
  std::string what;
  try {
    PgStore s(pg_options("postgresql://u:secret@127.0.0.1:1/db?connect_timeout=2"));
  } catch (const std::exception& e) {
    what = e.what();
  }
  CHECK(what.find("secret") == std::string::npos);
  CHECK(what.find("postgresql://u:***@127.0.0.1:1/db") != std::string::npos);
  CHECK(what.find("check that PostgreSQL is running") != std::string::npos);
  auto o = pg_options(fresh_database());
  o.max_db_bytes = 1 << 20;
  CHECK_THROWS_WITH(PgStore(o), Catch::Contains("--db-max-mb limits a SQLite file"));
}
