// Crash safety with the real binary: `uwbfuse serve` (the simulator at high speed, a temporary
// database) is killed with SIGKILL during heavy ingest, then started again on the same file.
// PRAGMA integrity_check must say "ok"; of the fixes the WebSocket delivered before the kill, only
// a tail may be missing from SQLite (no holes: the writer commits the queue in order), at most one
// batch of it. The measured loss (rows, and milliseconds of wall time before the kill) is printed;
// docs/storage.md states the bound. The test stops by itself: every wait has a deadline.
#include <catch2/catch.hpp>

#include <sqlite3.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

#include "loopback_client.h"
#include "server_process.h"

using namespace std::chrono_literals;
using json = nlohmann::json;
using uwbfuse::test::ServerProcess;
using uwbfuse::test::WsClient;

namespace {

// One fix identified as the stream and the table both name it (t is stored as a double; the JSON
// carries it with enough digits to round-trip, so a match is exact after rounding to 1 us).
using FixId = std::tuple<std::string, std::string, long long>;
long long micro(double t) { return std::llround(t * 1e6); }

struct Db {
  sqlite3* db = nullptr;
  explicit Db(const std::string& path) {
    REQUIRE(sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK);
  }
  ~Db() { sqlite3_close(db); }
  std::string text(const std::string& sql) const {
    sqlite3_stmt* s = nullptr;
    REQUIRE(sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr) == SQLITE_OK);
    std::string out;
    if (sqlite3_step(s) == SQLITE_ROW && sqlite3_column_text(s, 0))
      out = reinterpret_cast<const char*>(sqlite3_column_text(s, 0));
    sqlite3_finalize(s);
    return out;
  }
  long long integer(const std::string& sql) const {
    sqlite3_stmt* s = nullptr;
    REQUIRE(sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr) == SQLITE_OK);
    long long v = -1;
    if (sqlite3_step(s) == SQLITE_ROW) v = sqlite3_column_int64(s, 0);
    sqlite3_finalize(s);
    return v;
  }
  std::set<FixId> fixes(long long run) const {
    sqlite3_stmt* s = nullptr;
    const std::string sql = "SELECT tag, source, t FROM fixes WHERE run = " + std::to_string(run);
    REQUIRE(sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr) == SQLITE_OK);
    std::set<FixId> out;
    while (sqlite3_step(s) == SQLITE_ROW)
      out.emplace(reinterpret_cast<const char*>(sqlite3_column_text(s, 0)),
                  reinterpret_cast<const char*>(sqlite3_column_text(s, 1)), micro(sqlite3_column_double(s, 2)));
    sqlite3_finalize(s);
    return out;
  }
};

struct TempDb {
  std::filesystem::path dir;
  TempDb() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "uwbfuse-crash-XXXXXX").string();
    REQUIRE(mkdtemp(tmpl.data()));
    dir = tmpl;
  }
  ~TempDb() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
  std::string db() const { return (dir / "crash.db").string(); }
};

}  // namespace

TEST_CASE("SIGKILL during heavy ingest: the file is intact and at most one batch is missing", "[integration.crash]") {
  TempDb tmp;
  // 50x real time: ~960 fixes/s and ~8,000 raw measurements/s into SQLite from the simulator.
  const double speed = 50;
  long long run = 0;
  struct Streamed {
    FixId id;
    long long ts;  // server wall clock when the fix was made, epoch ms
  };
  std::vector<Streamed> streamed;
  long long killed_at_ms = 0;
  {
    ServerProcess server(UWBFUSE_BIN, {"serve", "--listen", "127.0.0.1:0", "--db", tmp.db(), "--speed",
                                       std::to_string(speed)});
    const auto listening = server.wait_for("listening on", 20s);
    INFO(server.output());
    REQUIRE(listening);
    const int port = uwbfuse::test::port_from_listening_line(*listening);
    const auto run_line = server.wait_for(", run ", 5s);
    REQUIRE(run_line);
    run = std::stoll(run_line->substr(run_line->find(", run ") + 6));
    WsClient ws(port, "/api/v1/stream");
    // Stream for 2 s of wall time (100 s of the 170 s experiment), then kill mid-stream.
    const auto kill_at = std::chrono::steady_clock::now() + 2s;
    while (std::chrono::steady_clock::now() < kill_at) {
      auto msg = ws.read(5s);
      REQUIRE(msg);
      const json m = json::parse(*msg);
      if (m.value("type", "") != "fix") continue;
      streamed.push_back({{m.at("tag"), m.at("source"), micro(m.at("t").get<double>())}, m.at("ts").get<long long>()});
    }
    killed_at_ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                       std::chrono::system_clock::now().time_since_epoch()).count();
    server.signal(SIGKILL);
    REQUIRE(server.wait(10s) == 128 + SIGKILL);
    // The 170 s experiment lasts 3.4 s at 50x: the kill must have come while it was still ingesting.
    const auto finished = server.wait_for("finished", 1s);
    INFO("the simulated run ended before the kill (machine too slow to start?): " << finished.value_or(""));
    REQUIRE_FALSE(finished);
  }
  REQUIRE(streamed.size() > 500);
  REQUIRE(std::filesystem::exists(tmp.db() + "-wal"));  // killed with a live WAL: recovery is exercised

  // Restart on the same file: it opens (WAL recovery), serves, and the killed run's rows are there.
  // With a retention long enough to keep them, which health must report (the serve options path).
  {
    ServerProcess again(UWBFUSE_BIN, {"serve", "--listen", "127.0.0.1:0", "--db", tmp.db(), "--speed", "1",
                                      "--retain-fixes-days", "3650", "--retain-measurements-rows", "100000000"});
    const auto listening = again.wait_for("listening on", 20s);
    INFO(again.output());
    REQUIRE(listening);
    const auto h = uwbfuse::test::http_get(uwbfuse::test::port_from_listening_line(*listening), "/api/v1/health");
    CHECK(h.status == 200);
    const json storage = json::parse(h.body)["storage"];
    CHECK(storage["state"] == "ok");
    CHECK(storage["retention"]["enabled"] == true);
    CHECK(storage["retention"]["fixes"]["max_age_days"] == 3650);
    CHECK(storage["retention"]["measurements"]["max_rows"] == 100000000);
    CHECK(storage["alarm"].is_null());
    again.signal(SIGTERM);
    CHECK(again.wait(20s) == 0);
  }
  Db db(tmp.db());
  CHECK(db.text("PRAGMA integrity_check") == "ok");
  const std::set<FixId> stored = db.fixes(run);
  const long long last_stored_ts = db.integer("SELECT MAX(ts) FROM fixes WHERE run = " + std::to_string(run));
  REQUIRE(last_stored_ts > 0);
  std::size_t missing = 0, holes = 0;
  for (const auto& f : streamed) {
    if (stored.count(f.id)) continue;
    ++missing;
    if (f.ts < last_stored_ts) ++holes;  // older than a stored fix: lost from the middle
  }
  // The tail that never reached the file: wall time from the newest stored fix to the kill.
  const long long lost_window_ms = killed_at_ms - last_stored_ts;
  WARN("streamed " << streamed.size() << " fixes before SIGKILL; " << stored.size() << " of the run stored; "
                   << missing << " streamed fixes missing; newest stored fix made " << lost_window_ms
                   << " ms before the kill");
  CHECK(holes == 0);
  // One batch: the writer commits every batch_max_ms (100 ms) or 2,000 rows, whichever comes first.
  // What the kill can take is the batch still filling plus the one being committed; on this shared
  // machine a commit takes a few ms to tens of ms, so 100 ms + 100 ms + slack (docs/storage.md).
  CHECK(lost_window_ms <= 300);
  CHECK(missing <= 2000);
}
