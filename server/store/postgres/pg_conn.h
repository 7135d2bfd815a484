#pragma once
// Thin RAII over libpq, shaped like sqlite_db.h so that the PostgreSQL store reads like the SQLite
// one: a connection, statements whose values are bound 1-based, stepped row by row, errors as
// exceptions carrying the server's own message. SQL is written with SQLite's `?N` placeholders and
// sent with PostgreSQL's `$N`. A statement runs when first stepped and holds its whole result
// (every read the store makes is bounded by a LIMIT), except a streamed one (single-row mode) for
// reads that are not.
#include <libpq-fe.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace uwbfuse::server::store::pg {

class PgError : public std::runtime_error {
 public:
  // `sqlstate`: the server's five-character error code ("" when the client failed, e.g. a lost
  // connection); `connection_lost`: the connection is bad and must be re-established.
  PgError(const std::string& what, std::string sqlstate, bool connection_lost)
      : std::runtime_error(what), sqlstate_(std::move(sqlstate)), connection_lost_(connection_lost) {}
  const std::string& sqlstate() const { return sqlstate_; }
  bool connection_lost() const { return connection_lost_; }
 private:
  std::string sqlstate_;
  bool connection_lost_;
};

// The URI with any password replaced by "***", for messages, logs and /health.
std::string redact_uri(std::string_view uri);
// `postgresql://` or `postgres://`: the store for this --db is PostgreSQL.
bool is_postgres_uri(std::string_view db);

// `?N` placeholders as PostgreSQL's `$M`, numbered densely in order of first appearance (outside
// quoted literals): a value bound to a ?N the text does not use is not sent, because PostgreSQL
// refuses a parameter whose type nothing in the statement determines. `order` receives, for each
// $M, the N it stands for.
std::string to_dollar_params(std::string_view sql, std::vector<int>* order = nullptr);

class Stmt;

class Conn {
 public:
  // Connects (libpq connection URI). Throws PgError naming the redacted URI and libpq's reason.
  explicit Conn(const std::string& uri);
  ~Conn();
  Conn(const Conn&) = delete;
  Conn& operator=(const Conn&) = delete;

  PGconn* raw() const { return c_; }
  bool ok() const { return PQstatus(c_) == CONNECTION_OK; }
  // Re-establishes a lost connection; throws PgError when the server is still unreachable.
  void reconnect();
  void exec(const char* sql);                // statements without parameters or rows
  Stmt prepare(std::string_view sql);        // ?N placeholders, as in SQLite
  // COPY ... FROM STDIN with the text-format rows in `data` (escaped by copy_text).
  void copy_in(const std::string& copy_sql, const std::string& data);

  // Throws PgError for a result that is not `want` (and clears it).
  void check(PGresult* r, ExecStatusType want, std::string_view what) const;

 private:
  std::string uri_;
  PGconn* c_ = nullptr;
};

class Stmt {
 public:
  // `sql` with ?N placeholders.
  Stmt(Conn& conn, std::string_view sql) : conn_(&conn), sql_(to_dollar_params(sql, &order_)) {}
  Stmt(Stmt&&) noexcept = default;
  Stmt& operator=(Stmt&&) = delete;
  ~Stmt();

  Stmt& bind(int i, std::int64_t v);
  Stmt& bind(int i, int v) { return bind(i, static_cast<std::int64_t>(v)); }
  Stmt& bind(int i, double v);            // non-finite binds NULL, as the SQLite store does
  Stmt& bind(int i, std::string_view v);
  Stmt& bind_null(int i);
  Stmt& bind_blob(int i, std::string_view bytes);  // bytea, sent in binary

  // Single-row mode: rows are fetched one at a time as step() asks for them (for unbounded reads;
  // no other statement may run on the connection until this one is done or reset).
  Stmt& stream() { stream_ = true; return *this; }

  bool step();    // runs on the first call; true while a row is available
  void run();     // runs a statement without rows
  void reset();   // clears result and bindings: ready for new values
  std::int64_t changes() const { return changes_; }  // rows the last run() changed

  bool is_null(int col) const { return PQgetisnull(r_, row_, col) == 1; }
  std::int64_t i64(int col) const;
  double f64(int col) const;          // NULL reads as NaN
  std::string text(int col) const;
  std::string_view view(int col) const;  // valid until the next step/reset
  std::string blob(int col) const;    // a bytea column (text hex format decoded)
  std::optional<std::int64_t> opt_i64(int col) const {
    return is_null(col) ? std::nullopt : std::optional<std::int64_t>(i64(col));
  }

 private:
  void slot(int i);
  void execute();
  void clear_result();
  Conn* conn_;
  std::vector<int> order_;                          // $M -> N (filled before sql_ is)
  std::string sql_;
  std::vector<std::optional<std::string>> values_;  // by N - 1
  std::vector<unsigned> types_;                     // by N - 1: the bound value's type OID, 0 = inferred
  PGresult* r_ = nullptr;
  int row_ = -1;
  bool ran_ = false;
  bool stream_ = false;
  bool drained_ = false;
  std::int64_t changes_ = 0;
};

// RAII transaction: BEGIN, ROLLBACK on destruction unless commit() was called (a rollback on a
// lost connection is skipped: the server has already rolled back).
class Transaction {
 public:
  explicit Transaction(Conn& c) : c_(c) { c_.exec("BEGIN"); }
  ~Transaction();
  void commit() { c_.exec("COMMIT"); done_ = true; }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
 private:
  Conn& c_;
  bool done_ = false;
};

// COPY text-format cells: appended to a row buffer, tab between cells, "\n" after the row.
void copy_text(std::string& out, std::string_view text);   // backslash, tab, CR, LF escaped
void copy_double(std::string& out, double v);              // shortest round trip; \N when not finite
void copy_int(std::string& out, std::int64_t v);
inline void copy_null(std::string& out) { out += "\\N"; }


}  // namespace uwbfuse::server::store::pg
