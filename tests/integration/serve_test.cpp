// The real `uwbfuse serve` on loopback with the simulator at high speed and a temporary database:
// the WebSocket stream, REST, the CSV export and the SQLite rows, checked against an offline
// replay of the same simulated run; then SIGTERM, and nothing lost.
#include <signal.h>
#include <sqlite3.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "fix_csv.h"
#include "loopback_client.h"
#include "server_process.h"

using namespace std::chrono_literals;
using nlohmann::json;
using uwbfuse::test::http_get;
using uwbfuse::test::ServerProcess;
using uwbfuse::test::fixes_by_key;
using uwbfuse::test::parse_csv;
using uwbfuse::test::slurp;
using uwbfuse::test::WsClient;

namespace {

namespace fs = std::filesystem;

struct TempDir {
  fs::path path;
  TempDir() {
    char tmpl[] = "/tmp/uwbfuse-it-XXXXXX";
    path = mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path); }
};

int run_tool(const std::vector<std::string>& args) {
  ServerProcess p(UWBFUSE_BIN, args);
  auto code = p.wait(60s);
  INFO(p.output());
  REQUIRE(code.has_value());
  return *code;
}

long long sqlite_count(const fs::path& db, const std::string& sql) {
  sqlite3* h = nullptr;
  REQUIRE(sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  REQUIRE(sqlite3_prepare_v2(h, sql.c_str(), -1, &st, nullptr) == SQLITE_OK);
  REQUIRE(sqlite3_step(st) == SQLITE_ROW);
  const long long n = sqlite3_column_int64(st, 0);
  sqlite3_finalize(st);
  sqlite3_close(h);
  return n;
}

std::string sqlite_text(const fs::path& db, const std::string& sql) {
  sqlite3* h = nullptr;
  REQUIRE(sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  REQUIRE(sqlite3_prepare_v2(h, sql.c_str(), -1, &st, nullptr) == SQLITE_OK);
  REQUIRE(sqlite3_step(st) == SQLITE_ROW);
  const unsigned char* text = sqlite3_column_text(st, 0);
  std::string s = text ? reinterpret_cast<const char*>(text) : "";
  sqlite3_finalize(st);
  sqlite3_close(h);
  return s;
}

// The port of a `serve` that printed its listening line within 20 s (the test fails otherwise).
int listening_port(ServerProcess& server) {
  const auto listening = server.wait_for("listening on http://127.0.0.1:", 20s);
  INFO(server.output());
  REQUIRE(listening);
  return uwbfuse::test::port_from_listening_line(*listening);
}

}  // namespace

TEST_CASE("serve: a simulated run is streamed, stored and queryable, and equals the offline replay") {
  TempDir tmp;
  const auto rec = tmp.path / "r.jsonl", replayed = tmp.path / "f.csv", db = tmp.path / "t.db";
  REQUIRE(run_tool({"simulate", "--scenario", "paper", "--seed", "3", "--out", rec.string()}) == 0);
  // `serve --sim paper` runs the table's known setup (fusion/sim/paper_setup.h); replay is told it.
  REQUIRE(run_tool({"replay", "--in", rec.string(), "--out", replayed.string(), "--tag-height", "0.3",
                    "--anchor-bias-sigma", "0.01"}) == 0);
  const auto replay_rows = parse_csv(slurp(replayed));
  REQUIRE(replay_rows.size() > 1000);
  const auto replay_fixes = fixes_by_key(replay_rows);
  const std::size_t expected = replay_rows.size() - 1;

  ServerProcess server(UWBFUSE_BIN, {"serve", "--listen", "127.0.0.1:0", "--db", db.string(), "--sim", "paper",
                                     "--seed", "3", "--speed", "40"});
  const int port = listening_port(server);
  INFO(server.output());
  REQUIRE(port > 0);

  // The stream: collect fixes until the run has finished and the stream went quiet.
  WsClient ws(port, "/api/v1/stream");
  std::map<std::string, int> per_source;
  std::map<std::string, double> last_t;
  bool finished = false;
  int streamed = 0;
  const auto give_up = std::chrono::steady_clock::now() + 60s;
  while (std::chrono::steady_clock::now() < give_up) {
    auto msg = ws.read(finished ? 1500ms : 30000ms);
    if (!msg) break;
    const json m = json::parse(*msg);
    REQUIRE(m.at("type") == "fix");
    REQUIRE(m.at("tag") == "T0");
    const std::string source = m.at("source");
    REQUIRE((source == "uwb" || source == "fused"));
    REQUIRE(std::isfinite(m.at("x").get<double>()));
    REQUIRE(std::isfinite(m.at("y").get<double>()));
    const double t = m.at("t");
    if (last_t.count(source)) CHECK(t >= last_t[source]);  // in order, per source
    last_t[source] = t;
    ++per_source[source];
    ++streamed;
    if (!finished && streamed % 20 == 0) {
      while (server.read_line(1ms)) {
      }
      finished = server.output().find("finished") != std::string::npos;
    }
  }
  if (!finished) finished = server.wait_for("finished", 30s).has_value();
  REQUIRE(finished);
  CHECK(per_source["uwb"] > 100);
  CHECK(per_source["fused"] > 100);

  SECTION("REST answers about the run, CSV export equals the replay, SIGTERM loses nothing") {
    const json health = json::parse(http_get(port, "/api/v1/health").body);
    CHECK(health.at("status") == "ok");
    CHECK(health.at("run").at("started_ts").get<long long>() > 1700000000000LL);  // epoch ms
    CHECK(health.at("sources").size() >= 2);

    const json anchors = json::parse(http_get(port, "/api/v1/anchors").body);
    REQUIRE(anchors.at("anchors").size() == 3);
    CHECK(anchors["anchors"][1].at("x").get<double>() == Approx(1.2));

    const json points = json::parse(http_get(port, "/api/v1/reference-points").body);
    REQUIRE(points.at("reference_points").size() == 9);
    CHECK(points["reference_points"][0].at("x").get<double>() == Approx(0.9));

    const json tags = json::parse(http_get(port, "/api/v1/tags").body);
    REQUIRE(tags.at("tags").size() == 1);
    CHECK(tags["tags"][0].at("tag") == "T0");
    CHECK(tags["tags"][0].at("last").contains("fused"));

    // Every fix exactly once through cursor pagination, oldest first.
    std::set<long long> ids;
    std::string cursor;
    long long last_id = 0;
    int pages = 0;
    for (;;) {
      const auto r = http_get(port, "/api/v1/fixes?limit=700" + (cursor.empty() ? "" : "&cursor=" + cursor));
      REQUIRE(r.status == 200);
      const json page = json::parse(r.body);
      for (const auto& f : page.at("fixes")) {
        const long long id = f.at("id");
        CHECK(ids.insert(id).second);
        CHECK(id > last_id);
        last_id = id;
      }
      ++pages;
      if (page.at("next_cursor").is_null()) break;
      cursor = page["next_cursor"].get<std::string>();
      REQUIRE(pages < 1000);
    }
    CHECK(ids.size() == expected);

    const auto bad = http_get(port, "/api/v1/fixes?limit=abc");
    CHECK(bad.status == 400);
    CHECK(json::parse(bad.body).at("error").at("message").get<std::string>().find("limit") != std::string::npos);

    // The CSV export holds the same fixes as the offline replay of the same seed: same engine,
    // same device bytes, deterministic.
    const auto csv = http_get(port, "/api/v1/fixes.csv", 30s);
    REQUIRE(csv.status == 200);
    CHECK(csv.content_type.find("text/csv") != std::string::npos);
    const auto served = fixes_by_key(parse_csv(csv.body));
    REQUIRE(served.size() == replay_fixes.size());
    for (const auto& [key, xy] : replay_fixes) {
      auto it = served.find(key);
      REQUIRE(it != served.end());
      CHECK(it->second.first == Approx(xy.first).margin(1e-9));
      CHECK(it->second.second == Approx(xy.second).margin(1e-9));
    }

    // Prometheus scrapes /metrics: the store's counters agree with what was stored.
    const auto metrics = http_get(port, "/metrics");
    CHECK(metrics.status == 200);
    CHECK(metrics.content_type.find("text/plain") != std::string::npos);
    CHECK(metrics.body.find("# TYPE uwbfuse_store_fixes_written_total counter") != std::string::npos);
    CHECK(metrics.body.find("uwbfuse_store_fixes_written_total " + std::to_string(expected)) != std::string::npos);

    const json stats = json::parse(http_get(port, "/api/v1/stats").body);
    const double uwb_mean = stats.at("overall").at("uwb").at("mean");
    const double fused_mean = stats.at("overall").at("fused").at("mean");
    CHECK(uwb_mean > 0.02);
    CHECK(uwb_mean < 0.30);
    CHECK(fused_mean < uwb_mean);
    CHECK(stats.at("points").size() == 9);

    server.signal(SIGTERM);
    auto code = server.wait(20s);
    INFO(server.output());
    REQUIRE(code.has_value());
    CHECK(*code == 0);
    CHECK(sqlite_count(db, "SELECT count(*) FROM fixes") == static_cast<long long>(expected));
    CHECK(sqlite_count(db, "SELECT count(*) FROM runs WHERE stopped_ts IS NOT NULL") == 1);
    CHECK(sqlite_count(db, "SELECT count(*) FROM measurements") > 10000);
    CHECK(sqlite_text(db, "PRAGMA integrity_check") == "ok");

    // The stored raw measurements, exported and replayed, give the live run's fixes again.
    const auto exported = tmp.path / "exported.jsonl", exported_fixes = tmp.path / "exported.csv";
    REQUIRE(run_tool({"export-recording", "--db", db.string(), "--run", "1", "--out", exported.string()}) == 0);
    REQUIRE(run_tool({"replay", "--in", exported.string(), "--out", exported_fixes.string(), "--tag-height", "0.3",
                      "--anchor-bias-sigma", "0.01"}) == 0);
    const auto again = fixes_by_key(parse_csv(slurp(exported_fixes)));
    REQUIRE(again.size() == served.size());
    for (const auto& [key, xy] : served) {
      auto it = again.find(key);
      REQUIRE(it != again.end());
      CHECK(it->second.first == Approx(xy.first).margin(1e-9));
      CHECK(it->second.second == Approx(xy.second).margin(1e-9));
    }
  }
}

TEST_CASE("serve: SIGHUP does not stop it; SIGTERM afterwards still shuts down cleanly") {
  TempDir tmp;
  const auto db = tmp.path / "t.db";
  ServerProcess server(UWBFUSE_BIN, {"serve", "--listen", "127.0.0.1:0", "--db", db.string(), "--speed", "8"});
  const int port = listening_port(server);
  INFO(server.output());
  WsClient ws(port, "/api/v1/stream");
  REQUIRE(ws.read(5s));
  server.signal(SIGHUP);
  REQUIRE(server.wait_for("SIGHUP: ignored", 5s));
  // Still streaming after it.
  for (int k = 0; k < 20; ++k) REQUIRE(ws.read(5s));
  server.signal(SIGTERM);
  while (ws.read(10s)) {
  }
  CHECK(ws.close_code() == 1001);
  auto code = server.wait(20s);
  REQUIRE(code.has_value());
  CHECK(*code == 0);
  CHECK(server.output().find("stopped: ") != std::string::npos);
  CHECK(sqlite_count(db, "SELECT count(*) FROM runs WHERE stopped_ts IS NULL") == 0);
}

TEST_CASE("serve: SIGTERM in the middle of a run stores every fix that was streamed") {
  TempDir tmp;
  const auto db = tmp.path / "t.db";
  ServerProcess server(UWBFUSE_BIN, {"serve", "--listen", "127.0.0.1:0", "--db", db.string(), "--speed", "8"});
  const int port = listening_port(server);
  INFO(server.output());

  WsClient ws(port, "/api/v1/stream");
  std::vector<std::pair<std::string, double>> received;
  const auto until = std::chrono::steady_clock::now() + 3s;
  while (std::chrono::steady_clock::now() < until) {
    auto msg = ws.read(5s);
    REQUIRE(msg);
    const json m = json::parse(*msg);
    received.emplace_back(m.at("source").get<std::string>(), m.at("t").get<double>());
  }
  REQUIRE(received.size() > 20);

  server.signal(SIGTERM);
  // The server closes the stream with "going away" before it exits.
  while (ws.read(10s)) {
  }
  CHECK(ws.close_code() == 1001);
  auto code = server.wait(20s);
  REQUIRE(code.has_value());
  CHECK(*code == 0);

  for (const auto& [source, t] : received) {
    INFO(source << " fix at t = " << t << " s was streamed but is not in SQLite");
    CHECK(sqlite_count(db, "SELECT count(*) FROM fixes WHERE source = '" + source + "' AND abs(t - " +
                               std::to_string(t) + ") < 1e-5") == 1);
  }
  const long long stored = sqlite_count(db, "SELECT count(*) FROM fixes");
  CHECK(stored >= static_cast<long long>(received.size()));
  CHECK(server.output().find("stopped: " + std::to_string(stored) + " fixes") != std::string::npos);
  CHECK(sqlite_text(db, "PRAGMA integrity_check") == "ok");
}
