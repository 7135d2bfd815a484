#include "server/store/sqlite_db.h"

#include <cmath>
#include <cstring>
#include <limits>

namespace uwbfuse::server::store {

Db::Db(const std::string& path, int flags) : path_(path) {
  const int rc = sqlite3_open_v2(path.c_str(), &db_, flags, nullptr);
  if (rc != SQLITE_OK) {
    std::string msg = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    // SQLite says only "unable to open database file"; the OS error says why.
    if (db_ && sqlite3_system_errno(db_) != 0) msg += std::string(" (") + std::strerror(sqlite3_system_errno(db_)) + ")";
    sqlite3_close(db_);
    db_ = nullptr;
    throw SqliteError(msg, rc);
  }
  sqlite3_extended_result_codes(db_, 1);
}

Db::~Db() { sqlite3_close_v2(db_); }

void Db::exec(const char* sql) {
  char* err = nullptr;
  const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    std::string msg = std::string(err ? err : sqlite3_errstr(rc)) + " (in: " + sql + ")";
    sqlite3_free(err);
    throw SqliteError(msg, rc);
  }
}

Stmt Db::prepare(std::string_view sql) const {
  sqlite3_stmt* s = nullptr;
  const int rc = sqlite3_prepare_v2(db_, sql.data(), static_cast<int>(sql.size()), &s, nullptr);
  if (rc != SQLITE_OK)
    throw SqliteError(std::string(sqlite3_errmsg(db_)) + " (preparing: " + std::string(sql) + ")", rc);
  return Stmt(db_, s);
}

void Stmt::check(int rc, const char* what) {
  if (rc != SQLITE_OK) throw SqliteError(std::string(what) + ": " + sqlite3_errmsg(db_), rc);
}

Stmt& Stmt::bind(int i, std::int64_t v) {
  check(sqlite3_bind_int64(s_, i, v), "bind");
  return *this;
}

Stmt& Stmt::bind(int i, double v) {
  if (!std::isfinite(v)) return bind_null(i);
  check(sqlite3_bind_double(s_, i, v), "bind");
  return *this;
}

Stmt& Stmt::bind(int i, std::string_view v) {
  check(sqlite3_bind_text(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT), "bind");
  return *this;
}

Stmt& Stmt::bind_blob(int i, std::string_view bytes) {
  check(sqlite3_bind_blob64(s_, i, bytes.data(), bytes.size(), SQLITE_TRANSIENT), "bind");
  return *this;
}

Stmt& Stmt::bind_null(int i) {
  check(sqlite3_bind_null(s_, i), "bind");
  return *this;
}

bool Stmt::step() {
  const int rc = sqlite3_step(s_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  throw SqliteError(std::string(sqlite3_errmsg(db_)) + " (in: " + sqlite3_sql(s_) + ")", rc);
}

void Stmt::run() {
  while (step()) {
  }
}

void Stmt::reset() {
  sqlite3_reset(s_);
  sqlite3_clear_bindings(s_);
}

double Stmt::f64(int col) const {
  if (is_null(col)) return std::numeric_limits<double>::quiet_NaN();
  return sqlite3_column_double(s_, col);
}

std::string Stmt::text(int col) const {
  const auto* p = sqlite3_column_text(s_, col);
  return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(s_, col)))
           : std::string();
}

std::string Stmt::blob(int col) const {
  const auto* p = static_cast<const char*>(sqlite3_column_blob(s_, col));
  return p ? std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(s_, col))) : std::string();
}

}  // namespace uwbfuse::server::store
