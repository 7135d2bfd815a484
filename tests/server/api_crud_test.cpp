// Reference points CRUD, runs (start, stop) and arrivals through RestApi and the run owner over a
// real store; validation names the field; SQL-looking strings are data, never SQL.
#include "api_test_util.h"
#include "server/pipeline/sim_run.h"

using namespace uwbfuse;
using namespace uwbfuse::server;
using nlohmann::json;
using test::ApiFixture;

namespace {

std::string error_message(const HttpResponse& r, unsigned status, const std::string& code) {
  CHECK(r.status == status);
  const auto j = test::json_body(r);
  CHECK(j["error"]["code"] == code);
  return j["error"]["message"].get<std::string>();
}

}  // namespace

TEST_CASE("reference points: create, read, update, delete, with the listener told each time", "[api.crud]") {
  ApiFixture fx;
  std::vector<std::vector<store::StoredReferencePoint>> heard;
  fx.api.set_reference_points_listener([&](const auto& pts) { heard.push_back(pts); });

  const auto created = fx.as_admin("POST", "/api/v1/reference-points", R"({"name":"P3","x":1.5,"y":-2,"z":0.3})");
  REQUIRE(created.status == 201);
  const auto c = test::json_body(created);
  CHECK(c == json({{"id", 3}, {"name", "P3"}, {"x", 1.5}, {"y", -2.0}, {"z", 0.3}}));
  CHECK(created.headers.at(0) == std::pair<std::string, std::string>{"Location", "/api/v1/reference-points/3"});
  REQUIRE(heard.size() == 1);
  CHECK(heard[0].size() == 3);

  CHECK(test::json_body(fx.get("/api/v1/reference-points/3")) == c);
  const auto upd = fx.as_admin("PUT", "/api/v1/reference-points/1", R"({"name":"P1 moved","x":0.95,"y":0.9,"z":0.3})");
  REQUIRE(upd.status == 200);
  CHECK(test::json_body(upd)["name"] == "P1 moved");
  const auto list = test::json_body(fx.get("/api/v1/reference-points"))["reference_points"];
  REQUIRE(list.size() == 3);
  CHECK(list[0]["name"] == "P1 moved");  // update keeps the path order
  CHECK(list[0]["x"] == 0.95);
  CHECK(list[2]["id"] == 3);

  const auto del = fx.as_admin("DELETE", "/api/v1/reference-points/2");
  CHECK(del.status == 204);
  CHECK(del.body.empty());
  CHECK(fx.store.reference_points().size() == 2);
  CHECK(fx.get("/api/v1/reference-points/2").status == 404);
  CHECK(fx.as_admin("DELETE", "/api/v1/reference-points/2").status == 404);
  CHECK(fx.as_admin("PUT", "/api/v1/reference-points/2", R"({"name":"P2","x":0,"y":0,"z":0})").status == 404);
  // Statistics of the deleted point stay, without a name (docs/api.md).
  const auto stats = test::json_body(fx.get("/api/v1/stats"));
  bool found = false;
  for (const auto& p : stats["points"])
    if (p["ref_point"] == 2) {
      found = true;
      CHECK(p["name"].is_null());
    }
  CHECK(found);
  // A new point after a delete does not reuse a live id.
  const auto again = test::json_body(fx.as_admin("POST", "/api/v1/reference-points", R"({"name":"P4","x":0,"y":0,"z":0})"));
  CHECK(again["id"] == 4);
  CHECK(heard.size() == 4);
}

TEST_CASE("reference point bodies: each mistake names its field and changes nothing", "[api.crud]") {
  ApiFixture fx;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "body"},
      {"[1]", "body"},
      {R"({"x":0,"y":0,"z":0})", "name"},
      {R"({"name":"","x":0,"y":0,"z":0})", "name"},
      {R"({"name":7,"x":0,"y":0,"z":0})", "name"},
      {R"({"name":"a\nb","x":0,"y":0,"z":0})", "name"},
      {R"({"name":"P","y":0,"z":0})", "x"},
      {R"({"name":"P","x":"1","y":0,"z":0})", "x"},
      {R"({"name":"P","x":0,"y":2e4,"z":0})", "y"},
      {R"({"name":"P","x":0,"y":0})", "z"},
      {R"({"name":"P","x":0,"y":0,"z":0,"colour":"red"})", "colour"},
  };
  for (const auto& [body, field] : cases) {
    INFO(body);
    for (const auto& [method, path] : std::vector<std::pair<std::string, std::string>>{
             {"POST", "/api/v1/reference-points"}, {"PUT", "/api/v1/reference-points/1"}})
      CHECK_THAT(error_message(fx.as_admin(method, path, body), 400, "bad_body"), Catch::Contains(field));
  }
  CHECK(fx.store.reference_points().size() == 2);
  CHECK(fx.store.reference_points()[0].point.name == "P1");
  CHECK_THAT(error_message(fx.get("/api/v1/reference-points/abc"), 400, "bad_parameter"), Catch::Contains("id"));
  CHECK_THAT(error_message(fx.get("/api/v1/reference-points/0"), 400, "bad_parameter"), Catch::Contains("id"));
  CHECK(fx.get("/api/v1/reference-points/1/x").status == 404);
  const auto m = fx.get("/api/v1/reference-points/1");
  CHECK(m.status == 200);
  const auto not_allowed = fx.as_admin("POST", "/api/v1/reference-points/1", "{}");
  CHECK(not_allowed.status == 405);
  CHECK(not_allowed.headers.at(0).second == "GET, HEAD, PUT, DELETE");
}

TEST_CASE("name limits count characters, not UTF-8 bytes", "[api.crud]") {
  ApiFixture fx;
  std::string name;
  for (int i = 0; i < 64; ++i) name += "\xea\xb0\x80";  // U+AC00, 3 bytes in UTF-8: 192 bytes
  const auto ok = fx.as_admin("POST", "/api/v1/reference-points", json{{"name", name}, {"x", 0}, {"y", 0}, {"z", 0}}.dump());
  CHECK(ok.status == 201);
  const std::string message = error_message(
      fx.as_admin("POST", "/api/v1/reference-points", json{{"name", name + "\xea\xb0\x80"}, {"x", 0}, {"y", 0}, {"z", 0}}.dump()),
      400, "bad_body");
  CHECK_THAT(message, Catch::Contains("expected 1..64 characters, got 65"));
}

TEST_CASE("runs: start stops the current one and becomes current; stop sets that run's time only", "[api.crud]") {
  ApiFixture fx;
  CHECK(fx.runs.current_run() == fx.run);
  const auto started = fx.as_admin("POST", "/api/v1/runs", R"({"name":"walk 2","config":{"operator":"ana"}})");
  REQUIRE(started.status == 201);
  const auto s = test::json_body(started);
  CHECK(s["name"] == "walk 2");
  CHECK(s["config"]["operator"] == "ana");
  CHECK(s["stopped_ts"].is_null());
  const std::int64_t second = s["id"];
  CHECK(fx.runs.current_run() == second);  // the fixes go to it from now on
  const auto first = fx.store.run(fx.run);
  REQUIRE(first);
  REQUIRE(first->stopped_ts);  // the previous run, stopped where the new one started
  CHECK(*first->stopped_ts >= first->started_ts);
  CHECK(test::json_body(fx.get("/api/v1/stats"))["run"] == second);  // the stats follow the current run

  const std::string path = "/api/v1/runs/" + s["id"].dump();
  CHECK(test::json_body(fx.get(path)) == s);
  const auto stopped = fx.as_admin("POST", path + "/stop");
  REQUIRE(stopped.status == 200);
  CHECK(test::json_body(stopped)["stopped_ts"].is_number_integer());
  CHECK_THAT(error_message(fx.as_admin("POST", path + "/stop"), 409, "conflict"), Catch::Contains("already stopped"));
  CHECK(fx.as_admin("POST", "/api/v1/runs/999/stop").status == 404);
  CHECK(fx.get("/api/v1/runs/999").status == 404);
  CHECK(fx.store.run(fx.run)->stopped_ts == first->stopped_ts);  // stopping run 2 left run 1's time
  CHECK(fx.runs.current_run() == second);  // a stopped run keeps the fixes until another starts
  const auto runs = test::json_body(fx.get("/api/v1/runs"))["runs"];
  REQUIRE(runs.size() == 2);
  CHECK(runs[1]["id"] == s["id"]);

  CHECK_THAT(error_message(fx.as_admin("POST", "/api/v1/runs", R"({})"), 400, "bad_body"), Catch::Contains("name"));
  CHECK_THAT(error_message(fx.as_admin("POST", "/api/v1/runs", R"({"name":"x","config":[1]})"), 400, "bad_body"),
             Catch::Contains("config"));
  CHECK_THAT(error_message(fx.as_admin("POST", "/api/v1/runs", std::string(R"({"name":")") + std::string(201, 'n') + "\"}"),
                           400, "bad_body"),
             Catch::Contains("name"));
  CHECK_THAT(error_message(fx.as_admin("POST", path + "/stop", R"({"now":1})"), 400, "bad_body"), Catch::Contains("body"));
  CHECK(fx.store.runs().size() == 2);
}

TEST_CASE("arrivals: stored, listed, handed to the pipeline; validated", "[api.crud]") {
  ApiFixture fx;
  // A real (unstarted) simulator run behind the run owner: arrivals reach its mailbox.
  pipeline::SimRun sim({});
  pipeline::RunController runs(fx.store, &sim);
  REQUIRE(runs.begin("walk", "{}", 1'765'584'000'000) == fx.run + 1);
  fx.api.set_run_control(&runs);
  fx.run = runs.current_run();
  const std::string base = "/api/v1/runs/" + std::to_string(fx.run) + "/arrivals";
  const auto a = fx.as_admin("POST", base, R"({"tag":"T0","ref_point":2,"t":12.5})");
  REQUIRE(a.status == 201);
  const auto j = test::json_body(a);
  CHECK(j["tag"] == "T0");
  CHECK(j["ref_point"] == 2);
  CHECK(j["t"] == 12.5);
  CHECK(j["run"] == fx.run);
  const auto b = test::json_body(fx.as_admin("POST", base, R"({"tag":"T1","ref_point":1,"t":null})"));
  CHECK(b["t"].is_null());
  CHECK(sim.geometry_counters().arrivals == 2);
  const auto list = test::json_body(fx.get(base))["arrivals"];
  REQUIRE(list.size() == 2);
  CHECK(list[0] == j);
  test::RawDb raw(fx.dir.file("test.db"));
  CHECK(raw.scalar("SELECT COUNT(*) FROM arrivals WHERE run = " + std::to_string(fx.run)) == 2);

  const std::vector<std::pair<std::string, std::string>> bad = {
      {R"({"ref_point":1})", "tag"},
      {R"({"tag":"","ref_point":1})", "tag"},
      {R"({"tag":"T0"})", "ref_point"},
      {R"({"tag":"T0","ref_point":0})", "ref_point"},
      {R"({"tag":"T0","ref_point":1.5})", "ref_point"},
      {R"({"tag":"T0","ref_point":77})", "no reference point 77"},
      {R"({"tag":"T0","ref_point":1,"t":-1})", "t"},
      {R"({"tag":"T0","ref_point":1,"t":"soon"})", "t"},
      {R"({"tag":"T0","ref_point":1,"when":3})", "when"},
  };
  for (const auto& [body, field] : bad) {
    INFO(body);
    CHECK_THAT(error_message(fx.as_admin("POST", base, body), 400, "bad_body"), Catch::Contains(field));
  }
  CHECK(fx.as_admin("POST", "/api/v1/runs/999/arrivals", R"({"tag":"T0","ref_point":1})").status == 404);
  REQUIRE(fx.store.stop_run(fx.run, 1'765'584'100'000));
  CHECK(error_message(fx.as_admin("POST", base, R"({"tag":"T0","ref_point":1})"), 409, "conflict").size() > 0);
  CHECK(sim.geometry_counters().arrivals == 2);
  // An arrival for a run this server does not write to (another instance's) is stored, not applied.
  const std::string other = "/api/v1/runs/" + std::to_string(fx.run - 1) + "/arrivals";
  REQUIRE(fx.store.run(fx.run - 1));
  REQUIRE_FALSE(fx.store.run(fx.run - 1)->stopped_ts);
  CHECK(fx.as_admin("POST", other, R"({"tag":"T0","ref_point":1})").status == 201);
  CHECK(sim.geometry_counters().arrivals == 2);
  CHECK(raw.scalar("SELECT COUNT(*) FROM arrivals") == 3);
}

TEST_CASE("SQL-looking strings are data: parameterised everywhere", "[api.crud]") {
  ApiFixture fx;
  const std::string evil = "' OR 1=1 --";
  const auto r = fx.get("/api/v1/fixes", {{"tag", evil}});
  REQUIRE(r.status == 200);
  CHECK(test::json_body(r)["fixes"].empty());  // no tag is called that; 1=1 selected nothing
  const auto csv = fx.get("/api/v1/fixes.csv", {{"tag", evil}});
  REQUIRE(csv.status == 200);
  std::string rows, piece;
  for (int i = 0; i < 100; ++i) {
    piece.clear();
    const bool more = csv.next_chunk(piece);
    rows += piece;
    if (!more) break;
  }
  CHECK(rows.empty());
  CHECK(fx.get("/api/v1/fixes", {{"tag", "T0'; DROP TABLE fixes; --"}}).status == 200);
  CHECK(fx.get("/api/v1/stats", {{"run", "1 OR 1=1"}}).status == 400);
  CHECK(fx.get("/api/v1/runs/1 OR 1=1").status == 400);
  CHECK(fx.get("/api/v1/fixes", {{"cursor", "0_0 OR 1=1"}}).status == 400);
  // Stored as text, returned as text.
  const std::string name = "Robert'); DROP TABLE reference_points;--";
  const auto p = fx.as_admin("POST", "/api/v1/reference-points", json({{"name", name}, {"x", 0}, {"y", 0}, {"z", 0}}).dump());
  REQUIRE(p.status == 201);
  CHECK(test::json_body(p)["name"] == name);
  const auto run = fx.as_admin("POST", "/api/v1/runs", json({{"name", evil}}).dump());
  REQUIRE(run.status == 201);
  CHECK(test::json_body(run)["name"] == evil);
  const auto arr = fx.as_admin("POST", "/api/v1/runs/" + test::json_body(run)["id"].dump() + "/arrivals",
                               json({{"tag", evil}, {"ref_point", 1}}).dump());
  REQUIRE(arr.status == 201);
  CHECK(test::json_body(arr)["tag"] == evil);
  CHECK(fx.api.authenticate(evil) == std::nullopt);
  CHECK(fx.api.authenticate("uwbf_' OR 1=1 --") == std::nullopt);
  // Every table is intact.
  test::RawDb raw(fx.dir.file("test.db"));
  CHECK(raw.scalar("SELECT COUNT(*) FROM fixes") == 250);
  CHECK(raw.scalar("SELECT COUNT(*) FROM reference_points") == 3);
  CHECK(raw.scalar("SELECT COUNT(*) FROM api_tokens") == 2);
}
