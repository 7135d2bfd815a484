// Migrations: applied from empty, idempotent, atomic per file, errors that name file and line.
#include <catch2/catch.hpp>

#include <fstream>

#include "server/store/migrations.h"
#include "store_test_util.h"

using namespace uwbfuse;
using namespace uwbfuse::server::store;
using uwbfuse::test::RawDb;
using uwbfuse::test::TempDir;

namespace {

void write(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

int count_sql_files(const std::string& dir) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) n += e.path().extension() == ".sql";
  return n;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("migrations apply from empty and set user_version to the number of files", "[store.migrations]") {
  TempDir dir;
  const int files = count_sql_files(test::migrations_dir());
  REQUIRE(files >= 1);
  {
    SqliteStore store(test::options_for(dir));
    CHECK(store.schema_version() == files);
  }
  RawDb raw(dir.file("test.db"));
  CHECK(raw.scalar("PRAGMA user_version") == files);
  for (const char* table : {"runs", "anchors", "reference_points", "measurements", "fixes", "stats"})
    CHECK(raw.scalar(std::string("SELECT COUNT(*) FROM sqlite_master WHERE type='table' AND name='") + table + "'") == 1);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(raw.raw(), "PRAGMA journal_mode", -1, &s, nullptr);
  REQUIRE(sqlite3_step(s) == SQLITE_ROW);
  CHECK(std::string(reinterpret_cast<const char*>(sqlite3_column_text(s, 0))) == "wal");
  sqlite3_finalize(s);
}

TEST_CASE("re-opening applies nothing twice", "[store.migrations]") {
  TempDir dir;
  std::int64_t run = 0;
  {
    SqliteStore store(test::options_for(dir));
    run = store.begin_run("first", 1000, "{}");
  }
  SqliteStore again(test::options_for(dir));  // would fail on "table runs already exists" if re-applied
  CHECK(again.schema_version() == count_sql_files(test::migrations_dir()));
  REQUIRE(again.runs().size() == 1);
  CHECK(again.runs()[0].id == run);
  Db db(dir.file("test.db"), SQLITE_OPEN_READWRITE);
  CHECK(apply_migrations(db, test::migrations_dir()) == again.schema_version());
}

TEST_CASE("a broken migration is rolled back and named with its line", "[store.migrations]") {
  TempDir dir;
  const auto mig = dir.path() / "mig";
  std::filesystem::create_directories(mig);
  write(mig / "001_first.sql", "CREATE TABLE a (x INTEGER);\n");
  write(mig / "002_broken.sql",
        "-- adds b, then fails\n"
        "CREATE TABLE b (y INTEGER);\n"
        "\n"
        "INSERT INTO no_such_table VALUES (1);\n");
  Db db(dir.file("m.db"), SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  const std::string err = error_of([&] { apply_migrations(db, mig.string()); });
  CHECK_THAT(err, Catch::Contains("002_broken.sql"));
  CHECK_THAT(err, Catch::Contains("line 4"));
  CHECK_THAT(err, Catch::Contains("no_such_table"));
  CHECK(schema_version(db) == 1);
  RawDb raw(dir.file("m.db"));
  CHECK(raw.scalar("SELECT COUNT(*) FROM sqlite_master WHERE name='a'") == 1);
  CHECK(raw.scalar("SELECT COUNT(*) FROM sqlite_master WHERE name='b'") == 0);  // rolled back

  // Fixing the file lets the next start continue from version 1.
  write(mig / "002_broken.sql", "CREATE TABLE b (y INTEGER);\n");
  CHECK(apply_migrations(db, mig.string()) == 2);
}

TEST_CASE("migration files are validated", "[store.migrations]") {
  TempDir dir;
  const auto mig = dir.path() / "mig";
  std::filesystem::create_directories(mig);
  Db db(dir.file("m.db"), SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);

  SECTION("gaps in numbering") {
    write(mig / "001_a.sql", "CREATE TABLE a (x);");
    write(mig / "003_c.sql", "CREATE TABLE c (x);");
    CHECK_THAT(error_of([&] { apply_migrations(db, mig.string()); }), Catch::Contains("003_c.sql"));
    CHECK(schema_version(db) == 0);
  }
  SECTION("a file that manages its own transaction") {
    write(mig / "001_a.sql", "CREATE TABLE a (x);\nCOMMIT;\nCREATE TABLE b (x);");
    CHECK_THAT(error_of([&] { apply_migrations(db, mig.string()); }), Catch::Contains("line 2"));
  }
  SECTION("a database newer than the files") {
    db.exec("PRAGMA user_version = 7");
    write(mig / "001_a.sql", "CREATE TABLE a (x);");
    CHECK_THAT(error_of([&] { apply_migrations(db, mig.string()); }), Catch::Contains("version 7"));
  }
  SECTION("a missing folder") {
    CHECK_THAT(error_of([&] { apply_migrations(db, (mig / "nope").string()); }), Catch::Contains("--migrations"));
  }
}

TEST_CASE("opening an unusable path says what to do", "[store.migrations]") {
  TempDir dir;
  write(dir.path() / "plain-file", "x");
  auto o = test::options_for(dir);
  o.path = (dir.path() / "plain-file" / "sub" / "uwbfuse.db").string();  // parent is a file
  std::string err = error_of([&] { SqliteStore s(o); });
  CHECK_THAT(err, Catch::Contains("cannot open"));
  CHECK_THAT(err, Catch::Contains("--db PATH"));

  write(dir.path() / "garbage.db", std::string(4096, 'g'));
  o.path = dir.file("garbage.db");
  err = error_of([&] { SqliteStore s(o); });
  CHECK_THAT(err, Catch::Contains("not a database"));
  CHECK_THAT(err, Catch::Contains("--db PATH"));
  // A damaged file is called so, with what to do about it, not "a writable file".
  CHECK_THAT(err, Catch::Contains("is damaged: restore it from a backup"));
  CHECK_THAT(err, !Catch::Contains("writable file"));

  o.path = dir.file("nested/deeper/uwbfuse.db");  // parents are created
  CHECK(error_of([&] { SqliteStore s(o); }).empty());
  CHECK(std::filesystem::exists(o.path));
}
