#pragma once
// Thin RAII over the SQLite C API: one connection, prepared statements, errors as exceptions that
// carry SQLite's own message. Only what the store needs; no ORM.
#include <sqlite3.h>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace uwbfuse::server::store {

class SqliteError : public std::runtime_error {
 public:
  SqliteError(const std::string& what, int code) : std::runtime_error(what), code_(code) {}
  int code() const { return code_; }
 private:
  int code_;
};

// Errors that mean "this file cannot grow / cannot be written now" (a full disk or quota, an I/O
// error), as opposed to a bad statement: retrying at once is pointless, and writing can resume
// when space (or the device) comes back.
inline bool is_full_or_io(int code) {
  const int primary = code & 0xff;
  return primary == SQLITE_FULL || primary == SQLITE_IOERR;
}
inline bool is_full_or_io(const std::exception& e) {
  const auto* se = dynamic_cast<const SqliteError*>(&e);
  return se && is_full_or_io(se->code());
}

class Stmt;

class Db {
 public:
  // Opens (flags as sqlite3_open_v2). Throws SqliteError.
  Db(const std::string& path, int flags);
  ~Db();
  Db(const Db&) = delete;
  Db& operator=(const Db&) = delete;

  sqlite3* raw() const { return db_; }
  const std::string& path() const { return path_; }
  void exec(const char* sql);                 // throws SqliteError naming the statement
  Stmt prepare(std::string_view sql) const;   // throws SqliteError
  std::int64_t last_insert_id() const { return sqlite3_last_insert_rowid(db_); }
  std::string errmsg() const { return sqlite3_errmsg(db_); }

 private:
  sqlite3* db_ = nullptr;
  std::string path_;
};

// A prepared statement. Values are bound 1-based as in SQLite. Non-finite doubles bind as NULL,
// because SQLite would store NaN as NULL anyway and +/-Inf are never meaningful positions.
class Stmt {
 public:
  Stmt(sqlite3* db, sqlite3_stmt* s) : db_(db), s_(s) {}
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(Stmt&& o) noexcept : db_(o.db_), s_(o.s_) { o.s_ = nullptr; }
  Stmt& operator=(Stmt&&) = delete;
  Stmt(const Stmt&) = delete;

  Stmt& bind(int i, std::int64_t v);
  Stmt& bind(int i, int v) { return bind(i, static_cast<std::int64_t>(v)); }
  Stmt& bind(int i, double v);
  Stmt& bind(int i, std::string_view v);
  Stmt& bind_null(int i);
  Stmt& bind_blob(int i, std::string_view bytes);
  sqlite3_stmt* raw() const { return s_; }

  // Steps once: true when a row is available, false when done. Throws SqliteError.
  bool step();
  // Steps to completion (for statements without rows).
  void run();
  void reset();   // reset + clear bindings, so the statement is ready for new values

  bool is_null(int col) const { return sqlite3_column_type(s_, col) == SQLITE_NULL; }
  std::int64_t i64(int col) const { return sqlite3_column_int64(s_, col); }
  double f64(int col) const;          // NULL reads as NaN
  std::string text(int col) const;
  std::string blob(int col) const;    // the column's bytes as they are (NUL bytes included)
  std::optional<std::int64_t> opt_i64(int col) const {
    return is_null(col) ? std::nullopt : std::optional<std::int64_t>(i64(col));
  }

 private:
  void check(int rc, const char* what);
  sqlite3* db_;
  sqlite3_stmt* s_;
};

// RAII transaction: BEGIN IMMEDIATE on construction (so a busy writer is waited for up front,
// by busy_timeout), ROLLBACK on destruction unless commit() was called.
class Transaction {
 public:
  explicit Transaction(Db& db) : db_(db) { db_.exec("BEGIN IMMEDIATE"); }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_.raw(), "ROLLBACK", nullptr, nullptr, nullptr);
  }
  void commit() { db_.exec("COMMIT"); done_ = true; }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
 private:
  Db& db_;
  bool done_ = false;
};

}  // namespace uwbfuse::server::store
