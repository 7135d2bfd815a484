#pragma once
// Helpers shared by the store and API tests: a temporary folder removed afterwards, an independent
// SQLite connection for checking what the store wrote, and fix factories.
#include <sqlite3.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "server/store/fix_record.h"
#include "server/store/sqlite_store.h"

namespace uwbfuse::test {

class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "uwbfuse-data-XXXXXX").string();
    if (!mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

// A plain sqlite3 connection, independent of the store's code, for checking results.
class RawDb {
 public:
  explicit RawDb(const std::string& path) {
    if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK)
      throw std::runtime_error("cannot open " + path);
    sqlite3_busy_timeout(db_, 60000);
  }
  ~RawDb() { sqlite3_close(db_); }
  RawDb(const RawDb&) = delete;
  RawDb& operator=(const RawDb&) = delete;
  sqlite3* raw() const { return db_; }

  std::int64_t scalar(const std::string& sql) const {
    sqlite3_stmt* s = nullptr;
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &s, nullptr) != SQLITE_OK)
      throw std::runtime_error(std::string("prepare: ") + sqlite3_errmsg(db_));
    std::int64_t v = -1;
    if (sqlite3_step(s) == SQLITE_ROW) v = sqlite3_column_int64(s, 0);
    sqlite3_finalize(s);
    return v;
  }
  void exec(const std::string& sql) const {
    char* err = nullptr;
    if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
      std::string m = err ? err : "?";
      sqlite3_free(err);
      throw std::runtime_error(m);
    }
  }

 private:
  sqlite3* db_ = nullptr;
};

inline std::string migrations_dir() { return UWBFUSE_TEST_MIGRATIONS_DIR; }

inline server::store::StoreOptions options_for(const TempDir& dir, const std::string& name = "test.db") {
  server::store::StoreOptions o;
  o.path = dir.file(name);
  o.migrations_dir = migrations_dir();
  return o;
}

inline server::FixRecord make_fix(std::int64_t run, const std::string& tag, fusion::FixSource src, double t,
                                  std::int64_t ts) {
  server::FixRecord f;
  f.run_id = run;
  f.tag = tag;
  f.source = src;
  f.t = t;
  f.ts_ms = ts;
  f.p = {0.1 * t, -0.2 * t, 0.3};
  f.sxx = 1e-4;
  f.syy = 2e-4;
  f.szz = 1e-6;
  f.sxy = -3e-5;
  f.v = {0.01, -0.02, 0.0};
  return f;
}

}  // namespace uwbfuse::test
