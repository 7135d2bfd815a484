// REST handlers over a real store: status codes, JSON shapes of docs/api.md, validation errors
// that name the parameter, 404/405, PUT anchors, the streamed CSV export.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "server/api/rest_api.h"
#include "store_test_util.h"

using namespace uwbfuse;
using namespace uwbfuse::server;
using fusion::FixSource;
using nlohmann::json;
using test::TempDir;

namespace {

HttpRequest get(const std::string& path, std::vector<std::pair<std::string, std::string>> query = {}) {
  HttpRequest r;
  r.method = "GET";
  r.path = path;
  r.query = std::move(query);
  return r;
}

json body(const HttpResponse& r) {
  INFO(r.body);
  REQUIRE(r.content_type == "application/json");
  return json::parse(r.body);
}

void check_fix_shape(const json& f, bool with_id) {
  for (const char* k : {"run", "tag", "source", "t", "ts", "x", "y", "z", "sxx", "syy", "szz", "sxy", "vx", "vy", "vz",
                        "ref_point", "err", "quality"})
    CHECK(f.contains(k));
  CHECK(f.contains("id") == with_id);
  CHECK(f["ts"].is_number_integer());
  CHECK((f["source"] == "uwb" || f["source"] == "fused"));
  CHECK((f["quality"] == "ok" || f["quality"] == "degraded" || f["quality"] == "reinit"));
}

struct Fixture {
  TempDir dir;
  store::SqliteStore store{test::options_for(dir)};
  api::RestApi api{store, [] { return json{{"status", "ok"}, {"version", "0.1.0"}, {"uptime_s", 1.5}}; }};
  std::int64_t run = 0;

  Fixture() {
    store.put_anchors({{"A0", {0, 0, 0.3}}, {"A1", {1.2, 0, 0.3}}, {"A2", {0, 1.2, 0.3}}});
    store.put_reference_points({{"P1", {0.9, 0.9, 0.3}}, {"P2", {0.6, 0.9, 0.3}}});
    run = store.begin_run("sim paper seed 1", 1'765'584'000'000, R"({"sim":"paper"})");
    for (int i = 0; i < 250; ++i) {
      auto f = test::make_fix(run, i % 2 ? "T1" : "T0", i % 4 < 2 ? FixSource::Uwb : FixSource::Fused, i * 0.1,
                              1'765'584'000'000 + i * 100);
      f.ref_point = i < 100 ? 1 : (i < 200 ? 2 : -1);
      if (f.ref_point > 0) f.err = 0.01 * (i % 13);
      store.submit(f);
    }
    store.flush();
  }
};

std::string param_error(api::RestApi& api, const std::string& path, std::vector<std::pair<std::string, std::string>> q) {
  const auto r = api.handle(get(path, std::move(q)));
  CHECK(r.status == 400);
  const auto j = body(r);
  CHECK(j["error"]["code"] == "bad_parameter");
  return j["error"]["message"].get<std::string>();
}

}  // namespace

TEST_CASE("health merges the process view with storage counters", "[api.rest]") {
  Fixture fx;
  const auto r = fx.api.handle(get("/api/v1/health"));
  CHECK(r.status == 200);
  const auto j = body(r);
  CHECK(j["status"] == "ok");
  CHECK(j["version"] == "0.1.0");
  CHECK(j["storage"]["written_fixes"] == 250);
  CHECK(j["storage"]["queue_capacity"] == 65536);
  CHECK(j["storage"]["state"] == "ok");
  CHECK(j["storage"]["path"] == fx.store.path());
  for (const char* k : {"queue_depth", "written_measurements", "batches", "blocked_submits", "errors", "dropped_rows"})
    CHECK(j["storage"][k].is_number());
}

TEST_CASE("anchors, reference points, runs", "[api.rest]") {
  Fixture fx;
  auto a = body(fx.api.handle(get("/api/v1/anchors")));
  REQUIRE(a["anchors"].size() == 3);
  CHECK(a["anchors"][1] == json({{"id", "A1"}, {"x", 1.2}, {"y", 0.0}, {"z", 0.3}}));

  auto rp = body(fx.api.handle(get("/api/v1/reference-points")));
  REQUIRE(rp["reference_points"].size() == 2);
  CHECK(rp["reference_points"][0] == json({{"id", 1}, {"name", "P1"}, {"x", 0.9}, {"y", 0.9}, {"z", 0.3}}));

  auto runs = body(fx.api.handle(get("/api/v1/runs")));
  REQUIRE(runs["runs"].size() == 1);
  CHECK(runs["runs"][0]["id"] == fx.run);
  CHECK(runs["runs"][0]["name"] == "sim paper seed 1");
  CHECK(runs["runs"][0]["started_ts"] == 1'765'584'000'000);
  CHECK(runs["runs"][0]["stopped_ts"].is_null());
  CHECK(runs["runs"][0]["config"]["sim"] == "paper");
}

TEST_CASE("tags: the last fix of each tag and source", "[api.rest]") {
  Fixture fx;
  const auto j = body(fx.api.handle(get("/api/v1/tags")));
  REQUIRE(j["tags"].size() == 2);
  CHECK(j["tags"][0]["tag"] == "T0");
  const auto& last = j["tags"][1]["last"];
  REQUIRE(last.contains("uwb"));
  REQUIRE(last.contains("fused"));
  check_fix_shape(last["uwb"], true);
  // T1 is odd i; the last odd i < 250 with i % 4 < 2 is 249 (uwb), with i % 4 >= 2 is 247 (fused).
  CHECK(last["uwb"]["t"].get<double>() == Approx(24.9));
  CHECK(last["fused"]["t"].get<double>() == Approx(24.7));
  CHECK(last["fused"]["ref_point"].is_null());
  CHECK(last["fused"]["err"].is_null());
}

TEST_CASE("fixes: pages with a cursor, filters, shape", "[api.rest]") {
  Fixture fx;
  std::vector<json> all;
  std::optional<std::string> cursor;
  int pages = 0;
  do {
    std::vector<std::pair<std::string, std::string>> q = {{"tag", "T0"}, {"source", "fused"}, {"limit", "20"}};
    if (cursor) q.emplace_back("cursor", *cursor);
    const auto r = fx.api.handle(get("/api/v1/fixes", q));
    REQUIRE(r.status == 200);
    const auto j = body(r);
    for (const auto& f : j["fixes"]) all.push_back(f);
    cursor = j["next_cursor"].is_null() ? std::nullopt : std::optional<std::string>(j["next_cursor"]);
    ++pages;
  } while (cursor && pages < 100);
  // T0 = even i; fused = i % 4 in {2, 3} -> i % 4 == 2: 62 of 250.
  REQUIRE(all.size() == 62);
  CHECK(pages == 4);
  for (std::size_t i = 0; i < all.size(); ++i) {
    check_fix_shape(all[i], true);
    CHECK(all[i]["tag"] == "T0");
    CHECK(all[i]["source"] == "fused");
    if (i) CHECK(all[i]["ts"].get<std::int64_t>() > all[i - 1]["ts"].get<std::int64_t>());
  }
  CHECK(all[0]["ref_point"] == 1);
  CHECK(all[0]["err"].get<double>() == Approx(0.02));

  // from/to in both notations select the same window (ts are 1765584000000 + 100 i;
  // `date -u -d @1765584000` = 2025-12-13T00:00:00Z).
  const auto by_ms = body(fx.api.handle(get("/api/v1/fixes", {{"from", "1765584001000"}, {"to", "1765584002000"}})));
  const auto by_iso = body(fx.api.handle(
      get("/api/v1/fixes", {{"from", "2025-12-13T00:00:01Z"}, {"to", "2025-12-13T01:00:02.000+01:00"}})));
  CHECK(by_ms["fixes"].size() == 11);
  CHECK(by_iso == by_ms);
  CHECK(body(fx.api.handle(get("/api/v1/fixes", {{"run", std::to_string(fx.run + 1)}})))["fixes"].empty());
  const auto def = body(fx.api.handle(get("/api/v1/fixes")));
  CHECK(def["fixes"].size() == 250);
  CHECK(def["next_cursor"].is_null());
}

TEST_CASE("fixes: every bad parameter is a 400 naming it", "[api.rest]") {
  Fixture fx;
  const std::string p = "/api/v1/fixes";
  CHECK_THAT(param_error(fx.api, p, {{"limit", "0"}}), Catch::Contains("limit"));
  CHECK_THAT(param_error(fx.api, p, {{"limit", "10001"}}), Catch::Contains("1..10000"));
  CHECK_THAT(param_error(fx.api, p, {{"limit", "ten"}}), Catch::Contains("limit"));
  CHECK_THAT(param_error(fx.api, p, {{"source", "gps"}}), Catch::Contains("source"));
  CHECK_THAT(param_error(fx.api, p, {{"run", "-3"}}), Catch::Contains("run"));
  CHECK_THAT(param_error(fx.api, p, {{"run", "1.5"}}), Catch::Contains("run"));
  CHECK_THAT(param_error(fx.api, p, {{"tag", ""}}), Catch::Contains("tag"));
  CHECK_THAT(param_error(fx.api, p, {{"tag", std::string(65, 'x')}}), Catch::Contains("tag"));
  CHECK_THAT(param_error(fx.api, p, {{"from", "yesterday"}}), Catch::Contains("parameter: from"));
  CHECK_THAT(param_error(fx.api, p, {{"to", "2026-02-30T00:00:00Z"}}), Catch::Contains("parameter: to"));
  CHECK_THAT(param_error(fx.api, p, {{"from", "2000"}, {"to", "1000"}}), Catch::Contains("later than"));
  CHECK_THAT(param_error(fx.api, p, {{"cursor", "abc"}}), Catch::Contains("cursor"));
  CHECK_THAT(param_error(fx.api, p, {{"colour", "red"}}), Catch::Contains("colour"));
  CHECK_THAT(param_error(fx.api, p, {{"tag", "T0"}, {"tag", "T1"}}), Catch::Contains("more than once"));
  CHECK_THAT(param_error(fx.api, "/api/v1/fixes.csv", {{"limit", "5"}}), Catch::Contains("limit"));
  CHECK_THAT(param_error(fx.api, "/api/v1/stats", {{"run", "x"}}), Catch::Contains("run"));
  CHECK_THAT(param_error(fx.api, "/api/v1/anchors", {{"x", "1"}}), Catch::Contains("x"));
}

TEST_CASE("fixes.csv streams the selection through next_chunk", "[api.rest]") {
  Fixture fx;
  auto r = fx.api.handle(get("/api/v1/fixes.csv", {{"tag", "T1"}}));
  REQUIRE(r.status == 200);
  CHECK_THAT(r.content_type, Catch::StartsWith("text/csv"));
  REQUIRE(r.next_chunk);
  CHECK(r.body == "id,run,t,ts,tag,source,x,y,z,sxx,syy,szz,sxy,vx,vy,vz,ref_point,err,quality\r\n");
  std::string all = r.body, piece;
  int calls = 0;
  for (bool more = true; more && calls < 1000; ++calls) {
    piece.clear();
    more = r.next_chunk(piece);
    all += piece;
  }
  CHECK(std::count(all.begin(), all.end(), '\n') == 126);  // header + 125 odd i
  CHECK(all.find(",T0,") == std::string::npos);
}

TEST_CASE("stats: per point and overall for the latest run by default", "[api.rest]") {
  Fixture fx;
  const auto j = body(fx.api.handle(get("/api/v1/stats")));
  CHECK(j["run"] == fx.run);
  REQUIRE(j["overall"].contains("uwb"));
  REQUIRE(j["overall"].contains("fused"));
  CHECK(j["overall"]["uwb"]["n"].get<int>() + j["overall"]["fused"]["n"].get<int>() == 200);
  REQUIRE(j["points"].size() == 2);
  CHECK(j["points"][0]["ref_point"] == 1);
  CHECK(j["points"][0]["name"] == "P1");
  CHECK(j["points"][0]["x"] == 0.9);
  const auto& s = j["points"][1]["uwb"];
  for (const char* k : {"n", "mean", "max", "rmse", "std", "cep50", "cep95"}) CHECK(s[k].is_number());
  CHECK(s["max"].get<double>() >= s["cep95"].get<double>());
  CHECK(body(fx.api.handle(get("/api/v1/stats", {{"run", std::to_string(fx.run)}}))) == j);
  const auto missing = fx.api.handle(get("/api/v1/stats", {{"run", "999"}}));
  CHECK(missing.status == 404);
}

TEST_CASE("stats before any run", "[api.rest]") {
  TempDir dir;
  store::SqliteStore store(test::options_for(dir));
  api::RestApi api(store, nullptr);
  const auto j = body(api.handle(get("/api/v1/stats")));
  CHECK(j["run"].is_null());
  CHECK(j["overall"].empty());
  CHECK(body(api.handle(get("/api/v1/health")))["status"] == "ok");
}

TEST_CASE("unknown paths are 404, wrong methods 405 with Allow", "[api.rest]") {
  Fixture fx;
  for (const char* p : {"/api/v1/nope", "/api/v1/", "/api/v2/fixes", "/api/v1/fixes/", "/"}) {
    const auto r = fx.api.handle(get(p));
    CHECK(r.status == 404);
    CHECK(body(r)["error"]["code"] == "not_found");
  }
  HttpRequest del = get("/api/v1/fixes");
  del.method = "DELETE";
  auto r = fx.api.handle(del);
  CHECK(r.status == 405);
  REQUIRE(r.headers.size() == 1);
  CHECK(r.headers[0] == std::pair<std::string, std::string>{"Allow", "GET, HEAD"});
  del.path = "/api/v1/anchors";
  r = fx.api.handle(del);
  CHECK(r.status == 405);
  CHECK(r.headers[0].second == "GET, HEAD, PUT");
  HttpRequest head = get("/api/v1/runs");
  head.method = "HEAD";
  CHECK(fx.api.handle(head).status == 200);
}

TEST_CASE("PUT anchors validates and replaces the set", "[api.rest]") {
  Fixture fx;
  std::vector<drivers::AnchorPosition> heard;
  fx.api.set_anchors_listener([&](const auto& a) { heard = a; });
  const std::string admin = api::create_token(fx.store, api::Role::admin, "").token;
  auto put = [&](const std::string& b) {
    HttpRequest r = get("/api/v1/anchors");
    r.method = "PUT";
    r.body = b;
    r.authorization = "Bearer " + admin;
    return fx.api.handle(r);
  };
  for (const char* bad : {"", "not json", "[]", R"({"anchors":{}})", R"({"anchors":[]})",
                          R"({"anchors":[{"id":"A0","x":0,"y":0}]})", R"({"anchors":[{"id":"A0","x":"0","y":0,"z":0}]})",
                          R"({"anchors":[{"id":"","x":0,"y":0,"z":0}]})", R"({"anchors":[{"id":"A 0","x":0,"y":0,"z":0}]})",
                          R"({"anchors":[{"id":"A0","x":0,"y":0,"z":0},{"id":"A0","x":1,"y":0,"z":0}]})",
                          R"({"anchors":[{"id":"A0","x":1e9,"y":0,"z":0}]})", R"({"anchors":[7]})"}) {
    const auto r = put(bad);
    INFO(bad << " -> " << r.body);
    CHECK(r.status == 400);
    CHECK(body(r)["error"]["code"] == "bad_body");
  }
  CHECK(fx.store.anchors().size() == 3);  // untouched by refused bodies
  CHECK(heard.empty());
  const auto ok = put(R"({"anchors":[{"id":"A0","x":0,"y":0,"z":0.3},{"id":"A3","x":1.2,"y":1.2,"z":0.3}]})");
  CHECK(ok.status == 200);
  CHECK(body(ok)["anchors"].size() == 2);
  REQUIRE(fx.store.anchors().size() == 2);
  CHECK(fx.store.anchors()[1].id == "A3");
  REQUIRE(heard.size() == 2);
  CHECK(heard[1].p.x() == 1.2);
}

TEST_CASE("JSON bodies refuse unknown fields and keys given twice, naming them", "[api.rest]") {
  Fixture fx;
  const std::string admin = api::create_token(fx.store, api::Role::admin, "").token;
  auto send = [&](const char* method, const std::string& path, const std::string& b) {
    HttpRequest r = get(path);
    r.method = method;
    r.body = b;
    r.authorization = "Bearer " + admin;
    return fx.api.handle(r);
  };
  const std::pair<const char*, const char*> cases[] = {
      {R"({"anchors":[{"id":"A0","x":0,"y":0,"z":0}],"replace":true})", "replace: unknown field (accepted: anchors)"},
      {R"({"anchors":[{"id":"A0","x":0,"y":0,"z":0,"sigma":0.01}]})",
       "anchors[0].sigma: unknown field (accepted: id, x, y, z)"},
      {R"({"anchors":[{"id":"A0","x":0,"y":0,"z":0}],"anchors":[{"id":"A9","x":5,"y":5,"z":5}]})",
       "anchors: given twice"},
      {R"({"anchors":[{"id":"A0","x":0,"x":3,"y":0,"z":0}]})", "x: given twice"},
  };
  for (const auto& [b, want] : cases) {
    const auto r = send("PUT", "/api/v1/anchors", b);
    INFO(b << " -> " << r.body);
    CHECK(r.status == 400);
    CHECK_THAT(body(r)["error"]["message"].get<std::string>(), Catch::Contains(want));
  }
  CHECK(fx.store.anchors().size() == 3);  // untouched
  // The same parser for every body: a reference point with a key twice.
  const auto p = send("POST", "/api/v1/reference-points", R"({"name":"P1","x":0.9,"y":0.9,"z":0.3,"name":"P2"})");
  CHECK(p.status == 400);
  CHECK_THAT(body(p)["error"]["message"].get<std::string>(), Catch::Contains("name: given twice"));
}
