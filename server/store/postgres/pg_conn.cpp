#include "server/store/postgres/pg_conn.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "server/store/shortest_double.h"

namespace uwbfuse::server::store::pg {
namespace {

// libpq's messages end in a newline and may span lines ("...\n\tThis probably means..."): one line.
std::string trimmed(const char* message) {
  std::string s;
  for (const char* p = message ? message : ""; *p; ++p) {
    if (*p == '\n' || *p == '\t') {
      if (!s.empty() && s.back() != ' ') s += ' ';
    } else {
      s += *p;
    }
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

// The type OIDs of pg_type.h (catalog/pg_type_d.h is a server header).
constexpr unsigned kInt8Oid = 20, kFloat8Oid = 701, kByteaOid = 17;

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

std::string redact_uri(std::string_view uri) {
  // scheme://user:password@host...: only the password goes.
  const auto scheme = uri.find("://");
  if (scheme == std::string_view::npos) return std::string(uri);
  const auto auth_start = scheme + 3;
  const auto at = uri.find('@', auth_start);
  const auto slash = uri.find('/', auth_start);
  std::string out(uri);
  if (at != std::string_view::npos && (slash == std::string_view::npos || at < slash)) {
    const auto colon = uri.find(':', auth_start);
    if (colon != std::string_view::npos && colon < at) out = std::string(uri.substr(0, colon + 1)) + "***" + std::string(uri.substr(at));
  }
  // ...?password=secret as a query parameter.
  const auto q = out.find("password=");
  if (q != std::string::npos) {
    const auto end = out.find('&', q);
    out = out.substr(0, q + 9) + "***" + (end == std::string::npos ? "" : out.substr(end));
  }
  return out;
}

bool is_postgres_uri(std::string_view db) {
  return db.rfind("postgresql://", 0) == 0 || db.rfind("postgres://", 0) == 0;
}

std::string to_dollar_params(std::string_view sql, std::vector<int>* order) {
  std::string out;
  out.reserve(sql.size());
  std::vector<int> seen;
  bool quoted = false;
  for (std::size_t i = 0; i < sql.size(); ++i) {
    const char c = sql[i];
    if (c == '\'') quoted = !quoted;
    if (c == '?' && !quoted && i + 1 < sql.size() && sql[i + 1] >= '0' && sql[i + 1] <= '9') {
      int n = 0;
      while (i + 1 < sql.size() && sql[i + 1] >= '0' && sql[i + 1] <= '9') n = n * 10 + (sql[++i] - '0');
      auto it = std::find(seen.begin(), seen.end(), n);
      if (it == seen.end()) {
        seen.push_back(n);
        it = seen.end() - 1;
      }
      out += '$';
      out += std::to_string(it - seen.begin() + 1);
      continue;
    }
    out += c;
  }
  if (order) *order = std::move(seen);
  return out;
}

// ---- Conn ----------------------------------------------------------------------------------------

Conn::Conn(const std::string& uri) : uri_(uri) {
  c_ = PQconnectdb(uri.c_str());
  if (!c_ || PQstatus(c_) != CONNECTION_OK) {
    const std::string why = c_ ? trimmed(PQerrorMessage(c_)) : "out of memory";
    if (c_) PQfinish(c_);
    c_ = nullptr;
    throw PgError("cannot connect to " + redact_uri(uri) + ": " + why, "", true);
  }
  // Notices (e.g. "relation already exists, skipping") are not errors: keep them off stderr.
  PQsetNoticeProcessor(c_, [](void*, const char*) {}, nullptr);
}

Conn::~Conn() {
  if (c_) PQfinish(c_);
}

void Conn::reconnect() {
  if (!c_) {
    c_ = PQconnectdb(uri_.c_str());
  } else {
    PQreset(c_);
  }
  if (!c_ || PQstatus(c_) != CONNECTION_OK)
    throw PgError("cannot connect to " + redact_uri(uri_) + ": " + (c_ ? trimmed(PQerrorMessage(c_)) : "out of memory"),
                  "", true);
  PQsetNoticeProcessor(c_, [](void*, const char*) {}, nullptr);
}

void Conn::check(PGresult* r, ExecStatusType want, std::string_view what) const {
  if (r && PQresultStatus(r) == want) return;
  const char* state = r ? PQresultErrorField(r, PG_DIAG_SQLSTATE) : nullptr;
  std::string message = r ? trimmed(PQresultErrorMessage(r)) : "";
  if (message.empty()) message = trimmed(PQerrorMessage(c_));
  const bool lost = PQstatus(c_) != CONNECTION_OK || !state;
  std::string code = state ? state : "";
  if (r) PQclear(r);
  // Class 08 (connection exception) and 57P (operator intervention: admin shutdown, crash) mean
  // the server went away, whatever the socket says yet.
  const bool gone = lost || code.rfind("08", 0) == 0 || code.rfind("57P", 0) == 0;
  throw PgError(std::string(what.substr(0, 200)) + ": " + message, code, gone);
}

void Conn::exec(const char* sql) {
  if (!c_) throw PgError("not connected to " + redact_uri(uri_), "", true);
  PGresult* r = PQexec(c_, sql);
  check(r, PGRES_COMMAND_OK, sql);
  PQclear(r);
}

Stmt Conn::prepare(std::string_view sql) { return Stmt(*this, sql); }

void Conn::copy_in(const std::string& copy_sql, const std::string& data) {
  if (!c_) throw PgError("not connected to " + redact_uri(uri_), "", true);
  PGresult* r = PQexec(c_, copy_sql.c_str());
  check(r, PGRES_COPY_IN, copy_sql);
  PQclear(r);
  if (PQputCopyData(c_, data.data(), static_cast<int>(data.size())) != 1 || PQputCopyEnd(c_, nullptr) != 1)
    throw PgError(copy_sql.substr(0, 60) + ": " + trimmed(PQerrorMessage(c_)), "", PQstatus(c_) != CONNECTION_OK);
  r = PQgetResult(c_);
  PGresult* extra = nullptr;
  try {
    check(r, PGRES_COMMAND_OK, copy_sql);
  } catch (...) {
    while ((extra = PQgetResult(c_)) != nullptr) PQclear(extra);
    throw;
  }
  PQclear(r);
  while ((extra = PQgetResult(c_)) != nullptr) PQclear(extra);
}

// ---- Stmt ----------------------------------------------------------------------------------------

Stmt::~Stmt() { clear_result(); }

void Stmt::slot(int i) {
  if (i < 1) throw std::invalid_argument("parameter index must be >= 1");
  if (static_cast<int>(values_.size()) < i) {
    values_.resize(static_cast<std::size_t>(i));
    types_.resize(static_cast<std::size_t>(i), 0);
  }
}

Stmt& Stmt::bind(int i, std::int64_t v) {
  slot(i);
  values_[static_cast<std::size_t>(i - 1)] = std::to_string(v);
  types_[static_cast<std::size_t>(i - 1)] = kInt8Oid;
  return *this;
}

Stmt& Stmt::bind(int i, double v) {
  if (!std::isfinite(v)) return bind_null(i);
  if (v == 0.0) v = 0.0;  // -0 stored as 0, as SQLite stores it: both stores read back the same
  slot(i);
  char buf[kShortestDoubleBufferSize];
  values_[static_cast<std::size_t>(i - 1)] = std::string(buf, write_shortest_double(buf, v));
  types_[static_cast<std::size_t>(i - 1)] = kFloat8Oid;
  return *this;
}

Stmt& Stmt::bind(int i, std::string_view v) {
  slot(i);
  values_[static_cast<std::size_t>(i - 1)] = std::string(v);
  types_[static_cast<std::size_t>(i - 1)] = 0;  // text: whatever the column is
  return *this;
}

Stmt& Stmt::bind_null(int i) {
  slot(i);
  values_[static_cast<std::size_t>(i - 1)].reset();
  types_[static_cast<std::size_t>(i - 1)] = 0;
  return *this;
}

Stmt& Stmt::bind_blob(int i, std::string_view bytes) {
  slot(i);
  values_[static_cast<std::size_t>(i - 1)] = std::string(bytes);
  types_[static_cast<std::size_t>(i - 1)] = kByteaOid;
  return *this;
}

void Stmt::clear_result() {
  if (r_) PQclear(r_);
  r_ = nullptr;
  if (stream_ && ran_ && !drained_ && conn_->raw()) {
    // Abandoned mid-stream: read the rest away so that the connection is usable again.
    PGresult* r;
    while ((r = PQgetResult(conn_->raw())) != nullptr) PQclear(r);
    drained_ = true;
  }
}

void Stmt::execute() {
  PGconn* c = conn_->raw();
  if (!c) throw PgError("not connected to the database", "", true);
  // Parameters in $M order; a ?N never bound is NULL.
  const int n = static_cast<int>(order_.size());
  std::vector<const char*> values(order_.size(), nullptr);
  std::vector<int> lengths(order_.size(), 0), formats(order_.size(), 0);
  std::vector<Oid> types(order_.size(), 0);
  for (std::size_t m = 0; m < order_.size(); ++m) {
    const auto k = static_cast<std::size_t>(order_[m] - 1);
    if (k >= values_.size() || !values_[k]) continue;
    values[m] = values_[k]->data();
    lengths[m] = static_cast<int>(values_[k]->size());
    types[m] = types_[k];
    formats[m] = types_[k] == kByteaOid ? 1 : 0;
  }
  ran_ = true;
  if (!stream_) {
    PGresult* r = PQexecParams(c, sql_.c_str(), n, types.data(), values.data(), lengths.data(), formats.data(), 0);
    const ExecStatusType st = r ? PQresultStatus(r) : PGRES_FATAL_ERROR;
    conn_->check(r, st == PGRES_TUPLES_OK ? PGRES_TUPLES_OK : PGRES_COMMAND_OK, sql_);
    r_ = r;
    const char* affected = PQcmdTuples(r_);
    changes_ = affected && *affected ? std::strtoll(affected, nullptr, 10) : 0;
    return;
  }
  drained_ = false;
  if (PQsendQueryParams(c, sql_.c_str(), n, types.data(), values.data(), lengths.data(), formats.data(), 0) != 1 ||
      PQsetSingleRowMode(c) != 1) {
    drained_ = true;
    conn_->check(nullptr, PGRES_TUPLES_OK, sql_);
  }
}

bool Stmt::step() {
  if (!stream_) {
    if (!ran_) execute();
    if (!r_) return false;
    ++row_;
    return row_ < PQntuples(r_);
  }
  if (!ran_) execute();
  if (drained_) return false;
  if (r_) PQclear(r_);
  r_ = PQgetResult(conn_->raw());
  if (!r_) {
    drained_ = true;
    return false;
  }
  const ExecStatusType st = PQresultStatus(r_);
  if (st == PGRES_SINGLE_TUPLE) {
    row_ = 0;
    return true;
  }
  PGresult* done = r_;
  r_ = nullptr;
  if (st == PGRES_TUPLES_OK) {  // the end of the rows
    PQclear(done);
    PGresult* rest;
    while ((rest = PQgetResult(conn_->raw())) != nullptr) PQclear(rest);
    drained_ = true;
    return false;
  }
  PGresult* rest;
  std::string_view what = sql_;
  try {
    conn_->check(done, PGRES_TUPLES_OK, what);
  } catch (...) {
    while ((rest = PQgetResult(conn_->raw())) != nullptr) PQclear(rest);
    drained_ = true;
    throw;
  }
  return false;
}

void Stmt::run() {
  while (step()) {
  }
}

void Stmt::reset() {
  clear_result();
  values_.clear();
  types_.clear();
  row_ = -1;
  ran_ = false;
  changes_ = 0;
}

std::int64_t Stmt::i64(int col) const {
  if (is_null(col)) return 0;
  return std::strtoll(PQgetvalue(r_, row_, col), nullptr, 10);
}

double Stmt::f64(int col) const {
  if (is_null(col)) return std::numeric_limits<double>::quiet_NaN();
  const char* s = PQgetvalue(r_, row_, col);
  double v = 0;
  const auto len = static_cast<std::size_t>(PQgetlength(r_, row_, col));
  const auto [p, ec] = std::from_chars(s, s + len, v);
  if (ec != std::errc()) return std::strtod(s, nullptr);  // "NaN", "Infinity"
  return v;
}

std::string Stmt::text(int col) const { return std::string(view(col)); }

std::string_view Stmt::view(int col) const {
  if (is_null(col)) return {};
  return {PQgetvalue(r_, row_, col), static_cast<std::size_t>(PQgetlength(r_, row_, col))};
}

std::string Stmt::blob(int col) const {
  const std::string_view v = view(col);
  // bytea's text output is hex: "\x" then two digits a byte.
  if (v.size() < 2 || v[0] != '\\' || v[1] != 'x') return std::string(v);
  std::string out;
  out.reserve((v.size() - 2) / 2);
  for (std::size_t k = 2; k + 1 < v.size(); k += 2)
    out += static_cast<char>(hex_value(v[k]) * 16 + hex_value(v[k + 1]));
  return out;
}

// ---- Transaction, COPY cells -----------------------------------------------------------------------

Transaction::~Transaction() {
  if (done_ || !c_.raw() || !c_.ok()) return;
  PGresult* r = PQexec(c_.raw(), "ROLLBACK");
  if (r) PQclear(r);
}

void copy_text(std::string& out, std::string_view text) {
  for (const char c : text) {
    switch (c) {
      case '\\': out += "\\\\"; break;
      case '\t': out += "\\t"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      default: out += c;
    }
  }
}

void copy_double(std::string& out, double v) {
  if (!std::isfinite(v)) {
    copy_null(out);
    return;
  }
  if (v == 0.0) v = 0.0;  // as Stmt::bind
  char buf[kShortestDoubleBufferSize];
  out.append(buf, write_shortest_double(buf, v));
}

void copy_int(std::string& out, std::int64_t v) {
  char buf[24];
  const auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, p);
}

}  // namespace uwbfuse::server::store::pg
