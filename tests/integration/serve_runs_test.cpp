// The run owner through the real `uwbfuse serve` (server/pipeline/run_controller.h): a run started
// over REST takes the fixes from the next one on, stopping a run sets that run's stopped_ts only
// and shutdown ends the current run once; an arrival posted over REST scores the tag's following
// fixes against the point (/api/v1/stats), for its own run only; a second serve that cannot bind
// its port leaves the runs table as it was; a server's current run stays its own when another
// instance on the same database begins a newer one. Every answer is read over REST, as a client
// would.
#include <signal.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <thread>

#include "loopback_client.h"
#include "drivers/sim/paper_devices.h"
#include "server_process.h"

using namespace std::chrono_literals;
using nlohmann::json;
using uwbfuse::test::http_get;
using uwbfuse::test::ServerProcess;
using uwbfuse::test::TempDir;

namespace {

json get_json(int port, const std::string& target) {
  const auto r = http_get(port, target);
  INFO(target << ": " << r.body);
  REQUIRE(r.status == 200);
  return json::parse(r.body);
}

// Polls `pred` every 100 ms for up to 60 s (a guard against hanging, not a timing assertion).
bool eventually(const std::function<bool()>& pred) {
  for (int i = 0; i < 600; ++i) {
    if (pred()) return true;
    std::this_thread::sleep_for(100ms);
  }
  return pred();
}

std::size_t fixes_of(int port, std::int64_t run) {
  return get_json(port, "/api/v1/fixes?run=" + std::to_string(run) + "&limit=10000").at("fixes").size();
}

int port_of(ServerProcess& server) {
  const auto listening = server.wait_for("listening on", 20s);
  REQUIRE(listening);
  return uwbfuse::test::port_from_listening_line(*listening);
}

// Runs the binary to its end: its exit code and what it printed (stdout + stderr).
std::pair<int, std::string> run_binary(const std::string& args) { return uwbfuse::test::run_to_end(UWBFUSE_BIN, args); }

// The entry of reference point `id` in a /api/v1/stats body (null when it is not listed); it has
// a `uwb` or `fused` member only once fixes were scored against it.
json point_stats(const json& stats, std::int64_t id) {
  for (const auto& p : stats.at("points"))
    if (p.at("ref_point") == id) return p;
  return nullptr;
}

}  // namespace

TEST_CASE("serve: a run started over REST takes the fixes from then on; each run keeps its own stop", "[runs]") {
  TempDir dir("uwbfuse-runs");
  const std::string db = (dir.path / "runs.db").string();
  const std::string token = uwbfuse::test::create_token(UWBFUSE_BIN, db, "admin");
  std::int64_t first_stop = 0, second_stop = 0;
  {
    ServerProcess server(UWBFUSE_BIN, {"serve", "--speed", "2", "--listen", "127.0.0.1:0", "--db", db});
    const int port = port_of(server);
    REQUIRE(eventually([&] { return fixes_of(port, 1) > 0; }));

    const auto started = uwbfuse::test::http_request(port, "POST", "/api/v1/runs", token, R"({"name":"walk 3"})");
    INFO(started.body);
    REQUIRE(started.status == 201);
    const std::int64_t second = json::parse(started.body).at("id");
    CHECK(second == 2);
    // Fixes reach the new run, and every endpoint names it the current run.
    CHECK(eventually([&] { return fixes_of(port, second) > 0; }));
    CHECK(get_json(port, "/api/v1/health").at("run").at("id") == second);
    CHECK(get_json(port, "/api/v1/stats").at("run") == second);
    json runs = get_json(port, "/api/v1/runs").at("runs");
    REQUIRE(runs.size() == 2);
    REQUIRE(runs[0].at("stopped_ts").is_number());  // run 1 stopped when run 2 started
    first_stop = runs[0].at("stopped_ts");
    CHECK(runs[1].at("stopped_ts").is_null());
    const std::size_t first_count = fixes_of(port, 1);
    const std::size_t second_count = fixes_of(port, second);
    CHECK(eventually([&] { return fixes_of(port, second) > second_count + 10; }));
    CHECK(fixes_of(port, 1) == first_count);  // none of the later fixes went to run 1

    // Stopping run 2 sets its time only; run 1 keeps the time it was stopped at.
    const auto stopped = uwbfuse::test::http_request(port, "POST", "/api/v1/runs/2/stop", token, "{}");
    INFO(stopped.body);
    REQUIRE(stopped.status == 200);
    second_stop = json::parse(stopped.body).at("stopped_ts");
    runs = get_json(port, "/api/v1/runs").at("runs");
    CHECK(runs[0].at("stopped_ts") == first_stop);
    CHECK(runs[1].at("stopped_ts") == second_stop);
    server.signal(SIGTERM);
    REQUIRE(server.wait(20s) == 0);
  }
  // After the shutdown: both runs kept their own stop (the one going was stopped already); the
  // restart's own run is the one its shutdown ends.
  {
    ServerProcess again(UWBFUSE_BIN, {"serve", "--speed", "2", "--listen", "127.0.0.1:0", "--db", db});
    const int port = port_of(again);
    json runs = get_json(port, "/api/v1/runs").at("runs");
    REQUIRE(runs.size() == 3);
    CHECK(runs[0].at("stopped_ts") == first_stop);
    CHECK(runs[1].at("stopped_ts") == second_stop);
    CHECK(runs[2].at("stopped_ts").is_null());
    again.signal(SIGTERM);
    REQUIRE(again.wait(20s) == 0);
  }
  ServerProcess last(UWBFUSE_BIN, {"serve", "--speed", "2", "--listen", "127.0.0.1:0", "--db", db});
  const json runs = get_json(port_of(last), "/api/v1/runs").at("runs");
  REQUIRE(runs.size() == 4);
  CHECK(runs[0].at("stopped_ts") == first_stop);
  CHECK(runs[1].at("stopped_ts") == second_stop);
  CHECK(runs[2].at("stopped_ts").is_number());
}

TEST_CASE("serve: a second serve that cannot bind its port says so and leaves the runs as they were", "[runs]") {
  TempDir dir("uwbfuse-runs");
  const std::string db = (dir.path / "two.db").string();
  ServerProcess first(UWBFUSE_BIN, {"serve", "--speed", "2", "--listen", "127.0.0.1:0", "--db", db});
  const int port = port_of(first);
  const json before = get_json(port, "/api/v1/runs").at("runs");
  REQUIRE(before.size() == 1);
  const auto [code, out] = run_binary("serve --listen 127.0.0.1:" + std::to_string(port) + " --db " + db);
  INFO(out);
  CHECK(code != 0);
  CHECK_THAT(out, Catch::Contains("127.0.0.1:" + std::to_string(port) + " is in use"));
  CHECK(get_json(port, "/api/v1/runs").at("runs") == before);  // the failed start made, stopped, changed none
  CHECK(get_json(port, "/api/v1/health").at("run").at("id") == 1);
  CHECK(get_json(port, "/api/v1/stats").at("run") == 1);
}

TEST_CASE("serve: the current run is the one this server writes to and not the database's newest", "[runs]") {
  // Two serves on one database (as instances share a PostgreSQL): the second's run is the newest
  // stored, but the first's health, /stats and POST /runs keep to the first's own run.
  TempDir dir("uwbfuse-runs");
  const std::string db = (dir.path / "shared.db").string();
  const std::string token = uwbfuse::test::create_token(UWBFUSE_BIN, db, "admin");
  ServerProcess first(UWBFUSE_BIN, {"serve", "--speed", "2", "--listen", "127.0.0.1:0", "--db", db});
  const int port = port_of(first);
  ServerProcess second(UWBFUSE_BIN, {"serve", "--speed", "2", "--listen", "127.0.0.1:0", "--db", db});
  const int other = port_of(second);
  REQUIRE(get_json(other, "/api/v1/health").at("run").at("id") == 2);
  REQUIRE(get_json(port, "/api/v1/runs").at("runs").size() == 2);
  CHECK(get_json(port, "/api/v1/health").at("run").at("id") == 1);
  CHECK(get_json(port, "/api/v1/stats").at("run") == 1);

  const auto started = uwbfuse::test::http_request(port, "POST", "/api/v1/runs", token, R"({"name":"walk 3"})");
  INFO(started.body);
  REQUIRE(started.status == 201);
  CHECK(json::parse(started.body).at("id") == 3);
  const json runs = get_json(port, "/api/v1/runs").at("runs");
  REQUIRE(runs.size() == 3);
  CHECK(runs[0].at("stopped_ts").is_number());  // the first server's run, stopped where run 3 began
  CHECK(runs[1].at("stopped_ts").is_null());    // the second server's, still going
  CHECK(get_json(other, "/api/v1/health").at("run").at("id") == 2);
  CHECK(eventually([&] { return fixes_of(port, 3) > 0; }));
  CHECK(get_json(port, "/api/v1/stats").at("run") == 3);
}

TEST_CASE("serve: an arrival posted over REST scores the tag's following fixes of that run", "[runs]") {
  TempDir dir("uwbfuse-arrival");
  const std::string db = (dir.path / "arrival.db").string();
  const std::string token = uwbfuse::test::create_token(UWBFUSE_BIN, db, "admin");
  // Live hardware as serve sees it: the paper's anchors and points (the built-in configuration),
  // T0 standing 2 cm from P2, its ranges paced over 60 s, no truth in the stream.
  const uwbfuse::drivers::sim::PaperDevices paper;
  const uwbfuse::fusion::Vec3 at = paper.reference_points()[1] + uwbfuse::fusion::Vec3(0.02, 0, 0);
  std::string lines;
  constexpr double kSpanS = 60.0;
  for (int i = 1; i <= 10 * kSpanS; ++i)
    for (const auto& a : paper.anchor_positions())
      lines += json{{"type", "range"}, {"t", 0.1 * i}, {"tag", "T0"}, {"anchor", a.id}, {"d", (a.p - at).norm()}}.dump() + "\n";
  const auto rec = dir.path / "still.jsonl";
  std::ofstream(rec) << lines;
  const std::string rate = std::to_string(static_cast<long>(static_cast<double>(lines.size()) / kSpanS));
  ServerProcess server(UWBFUSE_BIN, {"serve", "--uwb", "jsonl@file:" + rec.string() + "?rate=" + rate, "--listen",
                                     "127.0.0.1:0", "--db", db});
  const int port = port_of(server);
  REQUIRE(eventually([&] { return fixes_of(port, 1) > 0; }));
  const json p2 = get_json(port, "/api/v1/reference-points").at("reference_points").at(1);
  const std::int64_t p2_id = p2.at("id");
  CHECK_FALSE(point_stats(get_json(port, "/api/v1/stats"), p2_id).contains("uwb"));  // no truth: no point is scored

  const auto arrived = uwbfuse::test::http_request(port, "POST", "/api/v1/runs/1/arrivals", token,
                                                   json{{"tag", "T0"}, {"ref_point", p2_id}}.dump());
  INFO(arrived.body);
  REQUIRE(arrived.status == 201);
  json stats;
  const bool scored = eventually([&] {
    stats = get_json(port, "/api/v1/stats");
    const json p = point_stats(stats, p2_id);
    return p.is_object() && p.contains("uwb") && p.at("uwb").at("n").get<int>() >= 10;
  });
  INFO(stats.dump());
  REQUIRE(scored);
  CHECK(stats.at("run") == 1);
  CHECK(point_stats(stats, p2_id).at("uwb").at("mean").get<double>() < 0.2);  // m: the tag stands 2 cm off P2
  const json health = get_json(port, "/api/v1/health");
  CHECK(health.at("pipeline").at("geometry").at("arrivals") == 1);
  CHECK(health.at("pipeline").at("geometry").at("arrivals_dropped") == 0);
  // The same counters in /metrics: both are rendered from the Run's one registered collector.
  const auto metrics = http_get(port, "/metrics");
  REQUIRE(metrics.status == 200);
  CHECK_THAT(metrics.body, Catch::Contains("\nuwbfuse_pipeline_geometry_arrivals_total 1\n"));
  CHECK_THAT(metrics.body, Catch::Contains("\nuwbfuse_pipeline_geometry_arrivals_dropped_total 0\n"));

  // The arrival belongs to run 1: a new run's fixes are not scored against P2.
  const auto started = uwbfuse::test::http_request(port, "POST", "/api/v1/runs", token, R"({"name":"next"})");
  REQUIRE(started.status == 201);
  REQUIRE(eventually([&] { return fixes_of(port, 2) > 10; }));
  CHECK_FALSE(point_stats(get_json(port, "/api/v1/stats?run=2"), p2_id).contains("uwb"));
}
