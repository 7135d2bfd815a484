// Upgrades from every earlier schema version, built the way an old release built it: the real
// migration scripts run by a plain sqlite3 connection (not the store), rows inserted with plain
// SQL, then the file opened by the server's Store (its migrator).
#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>

#include "server/store/migrations.h"
#include "store_test_util.h"

using uwbfuse::server::store::list_migrations;
using uwbfuse::server::store::SqliteStore;
using uwbfuse::server::store::Store;
using uwbfuse::test::RawDb;
using uwbfuse::test::TempDir;

namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool has_column(const RawDb& db, const std::string& table, const std::string& column) {
  return db.scalar("SELECT COUNT(*) FROM pragma_table_info('" + table + "') WHERE name = '" + column + "'") == 1;
}

}  // namespace

TEST_CASE("a database built by the real scripts at each earlier version upgrades with its rows", "[store.upgrade]") {
  const auto files = list_migrations(uwbfuse::test::migrations_dir());
  REQUIRE(files.size() >= 3);
  for (std::size_t from = 1; from < files.size(); ++from) {
    INFO("from version " << from);
    TempDir dir;
    const std::string path = dir.file("old.db");
    {
      sqlite3* db = nullptr;
      REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
      sqlite3_close(db);
      RawDb raw(path);
      for (std::size_t i = 0; i < from; ++i) raw.exec(slurp(files[i].path));
      raw.exec("PRAGMA user_version = " + std::to_string(from));
      raw.exec("INSERT INTO runs (id, name, started_ts, config) VALUES (7, 'old run', 1000, '{}')");
      raw.exec("INSERT INTO measurements (run, t, kind, tag, line) VALUES (7, 0.5, 'range', 'T0', '{\"a\":1}')");
      raw.exec("INSERT INTO fixes (run, tag, source, t, ts, x, y, z) VALUES (7, 'T0', 'uwb', 0.5, 1500, 1, 2, 0.3)");
      raw.exec("INSERT INTO stats (run, ref_point, source, n, mean, max, rmse, std, cep50, cep95, updated_ts) "
               "VALUES (7, 0, 'uwb', 3, 0.1, 0.2, 0.15, 0.05, 0.1, 0.2, 1600)");
      raw.exec("INSERT INTO anchors (id, x, y, z) VALUES ('A0', 0, 0, 0.3)");
      raw.exec("INSERT INTO reference_points (id, name, x, y, z, ord) VALUES (1, 'P1', 0.9, 0.9, 0.3, 1)");
      if (from >= 2) {  // 002: tokens and arrivals
        raw.exec("INSERT INTO api_tokens (name, role, hash, created_ts) VALUES ('old', 'admin', '" +
                 std::string(64, 'b') + "', 1700)");
        raw.exec("INSERT INTO arrivals (run, tag, ref_point, t, ts) VALUES (7, 'T0', 1, 0.25, 1250)");
      }
      if (from < 3) CHECK_FALSE(has_column(raw, "measurements", "ts"));  // 003 adds it
      if (from < 4) CHECK_FALSE(has_column(raw, "fixes", "quality"));     // 004 adds it
    }
    auto o = uwbfuse::test::options_for(dir, "old.db");
    {
      SqliteStore store(o);
      CHECK(store.schema_version() == static_cast<int>(files.size()));
      REQUIRE(store.run(7));
      CHECK(store.run(7)->name == "old run");
      const auto page = store.fixes_page({}, std::nullopt, 10);
      REQUIRE(page.fixes.size() == 1);
      CHECK(page.fixes[0].fix.p.x() == 1.0);
      CHECK(page.fixes[0].fix.quality == uwbfuse::fusion::FixQuality::Ok);
      CHECK(store.stats(7).size() == 1);
      std::vector<std::string> lines;
      store.for_each_recording_line(7, [&](std::string_view l) { lines.emplace_back(l); });
      CHECK(lines == std::vector<std::string>{"{\"a\":1}"});
      REQUIRE(store.anchors().size() == 1);
      CHECK(store.anchors()[0].p.z() == 0.3);
      REQUIRE(store.reference_points().size() == 1);
      CHECK(store.reference_points()[0].point.name == "P1");
      if (from >= 2) {
        CHECK(store.tokens(true).size() == 1);
        CHECK(store.arrivals(7).size() == 1);
      }
      CHECK(store.add_arrival(7, "T0", 1, 1.0, 2).id > 0);
      CHECK(store.begin_run("after upgrade", 2000, "{}") > 7);
      // New writes use the new schema.
      store.submit_measurement(7, 1.0, "imu", "T0", "{\"b\":2}");
      CHECK(store.add_token("t", "read", std::string(64, 'a'), 1) > 0);
      store.flush();
    }
    RawDb raw(path);
    CHECK(raw.scalar("PRAGMA user_version") == static_cast<std::int64_t>(files.size()));
    CHECK(has_column(raw, "measurements", "ts"));
    CHECK(raw.scalar("SELECT COUNT(*) FROM measurements WHERE ts IS NULL") == 1);     // the old row
    CHECK(raw.scalar("SELECT COUNT(*) FROM measurements WHERE ts > 1000000000000") == 1);  // the new one
    CHECK(raw.scalar("SELECT COUNT(*) FROM sqlite_master WHERE name = 'api_tokens'") == 1);
    CHECK(raw.scalar("SELECT COUNT(*) FROM fixes") == 1);
    CHECK(has_column(raw, "fixes", "quality"));
    CHECK(raw.scalar("SELECT COUNT(*) FROM fixes WHERE quality = 'ok'") == 1);
  }
}

TEST_CASE("004 gives the fixes of a version-3 database quality 'ok' and admits only the three names", "[store.upgrade]") {
  const auto files = list_migrations(uwbfuse::test::migrations_dir());
  REQUIRE(files.size() >= 4);
  REQUIRE(files[3].path.filename() == "004_fix_quality.sql");
  TempDir dir;
  const std::string path = dir.file("v3.db");
  {
    sqlite3* db = nullptr;
    REQUIRE(sqlite3_open(path.c_str(), &db) == SQLITE_OK);
    sqlite3_close(db);
    RawDb raw(path);
    for (std::size_t i = 0; i < 3; ++i) raw.exec(slurp(files[i].path));
    raw.exec("PRAGMA user_version = 3");
    raw.exec("INSERT INTO runs (id, name, started_ts, config) VALUES (1, 'v3 run', 1000, '{}')");
    for (int i = 0; i < 5; ++i)
      raw.exec("INSERT INTO fixes (run, tag, source, t, ts, x, y, z) VALUES (1, 'T0', '" +
               std::string(i % 2 ? "fused" : "uwb") + "', " + std::to_string(i) + ", " + std::to_string(1000 + i) +
               ", 1, 2, 0.3)");
  }
  {
    SqliteStore store(uwbfuse::test::options_for(dir, "v3.db"));
    CHECK(store.schema_version() == static_cast<int>(files.size()));
    const auto page = store.fixes_page({}, std::nullopt, 10);
    REQUIRE(page.fixes.size() == 5);
    for (const auto& f : page.fixes) CHECK(f.fix.quality == uwbfuse::fusion::FixQuality::Ok);
    auto degraded = uwbfuse::test::make_fix(1, "T0", uwbfuse::fusion::FixSource::Fused, 9.0, 2000);
    degraded.quality = uwbfuse::fusion::FixQuality::Degraded;
    store.submit(degraded);
    store.flush();
    CHECK(store.counters().written_fixes == 1);
  }
  RawDb raw(path);
  CHECK(raw.scalar("SELECT COUNT(*) FROM fixes WHERE quality = 'ok'") == 5);
  CHECK(raw.scalar("SELECT COUNT(*) FROM fixes WHERE quality = 'degraded'") == 1);
  // NOT NULL with the default 'ok' (pragma_table_info gives the default as SQL text, quotes included).
  CHECK(raw.scalar("SELECT COUNT(*) FROM pragma_table_info('fixes') WHERE name = 'quality' AND \"notnull\" = 1 "
                   "AND dflt_value = '''ok'''") == 1);
  // The column's CHECK: a fourth name or NULL is refused, whoever writes.
  CHECK_THROWS(raw.exec("INSERT INTO fixes (run, tag, source, t, ts, quality) VALUES (1, 'T0', 'uwb', 1, 1, 'meh')"));
  CHECK_THROWS(raw.exec("INSERT INTO fixes (run, tag, source, t, ts, quality) VALUES (1, 'T0', 'uwb', 1, 1, NULL)"));
  CHECK_NOTHROW(raw.exec("INSERT INTO fixes (run, tag, source, t, ts, quality) VALUES (1, 'T0', 'uwb', 1, 1, 'reinit')"));
}
