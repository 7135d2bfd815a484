#include "server/store/postgres/pg_migrations.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "server/store/migrations.h"

namespace uwbfuse::server::store::pg {
namespace {

// Any fixed number: the key of the lock that serialises migrations across instances.
constexpr const char* kLockSql = "SELECT pg_advisory_lock(746185321)";
constexpr const char* kUnlockSql = "SELECT pg_advisory_unlock(746185321)";

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read migration " + p.string());
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void query(Conn& c, const char* sql) {
  auto s = c.prepare(sql);
  s.run();
}

int current_version(Conn& c) {
  c.exec("CREATE TABLE IF NOT EXISTS uwbfuse_schema (version INTEGER NOT NULL)");
  auto s = c.prepare("SELECT MAX(version) FROM uwbfuse_schema");
  s.step();
  return static_cast<int>(s.i64(0));
}

// Runs one file as one simple query (several statements) inside a transaction.
void apply_file(Conn& c, const MigrationFile& f) {
  const std::string text = read_file(f.path);
  Transaction tx(c);
  PGresult* r = PQexec(c.raw(), text.c_str());
  if (!r || PQresultStatus(r) != PGRES_COMMAND_OK) {
    int line = 0;
    if (const char* pos = r ? PQresultErrorField(r, PG_DIAG_STATEMENT_POSITION) : nullptr) {
      const auto at = std::min<std::size_t>(static_cast<std::size_t>(std::max(std::atoi(pos) - 1, 0)), text.size());
      line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(at), '\n'));
    }
    try {
      c.check(r, PGRES_COMMAND_OK, f.path.filename().string());
    } catch (const PgError& e) {
      throw std::runtime_error("migration " + f.path.string() + (line ? " line " + std::to_string(line) : "") +
                               ": " + e.what());
    }
  }
  PQclear(r);
  auto v = c.prepare("INSERT INTO uwbfuse_schema (version) VALUES (?1)");
  v.bind(1, f.number).run();
  auto old = c.prepare("DELETE FROM uwbfuse_schema WHERE version < ?1");
  old.bind(1, f.number).run();
  tx.commit();
}

}  // namespace

int apply_migrations(Conn& c, const std::string& dir) {
  const auto files = list_migrations((std::filesystem::path(dir) / "postgresql").string());
  query(c, kLockSql);
  struct Unlock {
    Conn& c;
    ~Unlock() {
      try {
        query(c, kUnlockSql);
      } catch (...) {
        // The lock is the session's: it goes with the connection in any case.
      }
    }
  } unlock{c};
  int version = current_version(c);
  const int newest = files.empty() ? 0 : files.back().number;
  if (version > newest)
    throw std::runtime_error("the database is at schema version " + std::to_string(version) + ", newer than the " +
                             std::to_string(newest) + " migrations in " + dir +
                             "/postgresql: run the uwbfuse that created it, or pass --migrations DIR of that version");
  for (const auto& f : files) {
    if (f.number <= version) continue;
    apply_file(c, f);
    version = f.number;
  }
  return version;
}

}  // namespace uwbfuse::server::store::pg
