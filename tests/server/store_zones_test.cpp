// Zones in the store (migration 007) and over REST: the set round-trips, events go through the
// batched writer and page by (ts, id) with the fixes' cursor, and every bad body is a 400 naming
// its field and changes nothing.
#include <catch2/catch.hpp>

#include "api_test_util.h"
#include "server/pipeline/zone_detector.h"

using namespace uwbfuse;
using nlohmann::json;
using test::ApiFixture;

namespace {

const char* kDock =
    R"({"dwell_s":0.5,"zones":[{"id":"dock","name":"Loading dock","polygon":[[0,0],[1,0],[1,1],[0,1]],"z_min":null,"z_max":2.5},)"
    R"({"id":"aisle-2","name":"Aisle 2","polygon":[[2,0],[3,0],[3,4],[2,4]]}]})";

zones::ZoneEvent event(const char* tag, const char* zone, bool enter, std::int64_t ts) {
  return {1, tag, zone, enter, static_cast<double>(ts) / 1000.0, ts};
}

}  // namespace

TEST_CASE("zones: a PUT is stored, read back in order with the options, and reaches the listener", "[api.zones]") {
  ApiFixture f;
  std::vector<zones::ZoneSet> heard;
  f.api.set_zones_listener([&](const zones::ZoneSet& s) { heard.push_back(s); });
  f.api.set_zone_occupants([] { return server::api::RestApi::ZoneOccupants{{"dock", {"T0", "T3"}}}; });

  const json empty = test::json_body(f.get("/api/v1/zones"));
  CHECK(empty == json{{"dwell_s", 1.0}, {"zones", json::array()}});

  const auto put = f.as_admin("PUT", "/api/v1/zones", kDock);
  REQUIRE(put.status == 200);
  const json got = test::json_body(f.get("/api/v1/zones"));
  CHECK(got["dwell_s"] == 0.5);
  REQUIRE(got["zones"].size() == 2);
  CHECK(got["zones"][0] == json{{"id", "dock"}, {"name", "Loading dock"}, {"polygon", {{0, 0}, {1, 0}, {1, 1}, {0, 1}}},
                                {"z_min", nullptr}, {"z_max", 2.5}, {"occupants", {"T0", "T3"}}});
  CHECK(got["zones"][1]["id"] == "aisle-2");
  CHECK(got["zones"][1]["occupants"] == json::array());
  CHECK(test::json_body(put) == got);
  REQUIRE(heard.size() == 1);
  CHECK(heard[0].zones.size() == 2);
  CHECK(heard[0].zones[0].z_max == std::optional<double>(2.5));
  CHECK(heard[0].dwell_s == 0.5);

  // Kept in the database: a second store on the same file reads the same set.
  f.store.close();
  server::store::SqliteStore again(test::options_for(f.dir));
  const auto set = again.zones();
  REQUIRE(set.zones.size() == 2);
  CHECK(set.zones[1].polygon == zones::Polygon{{2, 0}, {3, 0}, {3, 4}, {2, 4}});
  CHECK_FALSE(set.zones[1].z_min);
}

TEST_CASE("zones: bad bodies are 400 naming the field and change nothing", "[api.zones]") {
  ApiFixture f;
  REQUIRE(f.as_admin("PUT", "/api/v1/zones", kDock).status == 200);
  const std::string before = f.get("/api/v1/zones").body;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"("dock")", "the body must be a JSON object like"},
      {R"(12)", "the body must be a JSON object like"},
      {R"({"zones":[{"id":"a","name":"A","polygon":[[0,0],[1,0]]}]})", "zones[0].polygon: expected at least 3 points"},
      {R"({"zones":[{"id":"a","name":"A","polygon":[[0,0],[1,1],[1,0],[0,1]]}]})", "zones[0].polygon: edges 0 and 2 cross"},
      {R"({"zones":[{"id":"a","name":"A","polygon":[[0,0],[1,0],["x",1]]}]})", "zones[0].polygon[2][0]: expected a number"},
      {R"({"zones":[{"id":"a","name":"A","polygon":[[0,0],[1,0],[1e9,1]]}]})", "zones[0].polygon[2][0]: expected a finite number"},
      {R"({"zones":[{"id":"a","name":"A","polygon":[[0,0],[1,0],[1,0],[0,1]]}]})", "zones[0].polygon[2]: repeats"},
      {R"({"zones":[{"id":"a b","name":"A","polygon":[[0,0],[1,0],[0,1]]}]})", "zones[0].id:"},
      {R"({"zones":[{"id":"a","name":"","polygon":[[0,0],[1,0],[0,1]]}]})", "zones[0].name:"},
      {R"({"zones":[{"id":"a","name":"A","polygon":[[0,0],[1,0],[0,1]],"z_min":3,"z_max":1}]})", "zones[0].z_max: below z_min"},
      {R"({"zones":[{"id":"a","name":"A","polygon":[[0,0],[1,0],[0,1]],"z_min":"low"}]})", "zones[0].z_min: expected a number"},
      {R"({"zones":[{"id":"a","name":"A","polygon":[[0,0],[1,0],[0,1]],"colour":"red"}]})", "zones[0].colour: unknown field"},
      {R"({"zones":[{"id":"a","name":"A","polygon":[[0,0],[1,0],[0,1]]},{"id":"a","name":"B","polygon":[[0,0],[1,0],[0,1]]}]})",
       "zones[1].id: duplicate id a"},
      {R"({"zones":[],"dwell_s":-1})", "dwell_s:"},
      {R"({"zones":[],"dwell":1})", "dwell: unknown field"},
  };
  std::size_t bare_lists = 0;
  for (const auto& [body, message] : cases) {
    INFO(body);
    const auto r = f.as_admin("PUT", "/api/v1/zones", body);
    CHECK(r.status == 400);
    const json err = test::json_body(r);
    CHECK(err["error"]["code"] == "bad_body");
    CHECK_THAT(err["error"]["message"].get<std::string>(), Catch::StartsWith(message));
    // The same zones as a bare list are refused with the same message.
    const json parsed = json::parse(body, nullptr, false);
    if (!parsed.is_object() || parsed.size() != 1 || !parsed.contains("zones") || !parsed["zones"].is_array()) continue;
    const std::string list = parsed["zones"].dump();
    INFO(list);
    const auto bare = f.as_admin("PUT", "/api/v1/zones", list);
    CHECK(bare.status == 400);
    CHECK(test::json_body(bare)["error"] == err["error"]);
    ++bare_lists;
  }
  CHECK(bare_lists >= 10);
  const auto twice = f.as_admin("PUT", "/api/v1/zones", R"({"zones":[],"zones":[]})");
  CHECK(twice.status == 400);
  CHECK_THAT(twice.body, Catch::Contains("zones: given twice"));
  const auto dup = f.as_admin("PUT", "/api/v1/zones", R"([{"id":"a","id":"b","name":"A","polygon":[[0,0],[1,0],[0,1]]}])");
  CHECK(dup.status == 400);
  CHECK_THAT(dup.body, Catch::Contains("id: given twice"));
  CHECK(f.get("/api/v1/zones").body == before);
}

TEST_CASE("zones: a bare list of zones is the zone set with the default dwell", "[api.zones]") {
  ApiFixture f;
  const json set = json::parse(kDock);
  const std::string list = set["zones"].dump();  // [{"id":"dock",...},{"id":"aisle-2",...}]
  REQUIRE(list.front() == '[');
  const auto put = f.as_admin("PUT", "/api/v1/zones", list);
  REQUIRE(put.status == 200);
  const json got = test::json_body(f.get("/api/v1/zones"));
  CHECK(test::json_body(put) == got);
  CHECK(got["dwell_s"] == 1.0);
  REQUIRE(got["zones"].size() == 2);
  CHECK(got["zones"][0]["id"] == "dock");
  CHECK(got["zones"][0]["z_max"] == 2.5);
  CHECK(got["zones"][1]["polygon"] == set["zones"][1]["polygon"]);

  // The object form without dwell_s stores the same.
  json object = set;
  object.erase("dwell_s");
  REQUIRE(f.as_admin("PUT", "/api/v1/zones", object.dump()).status == 200);
  CHECK(test::json_body(f.get("/api/v1/zones")) == got);
  // An empty list clears the zones, as {"zones": []} does.
  REQUIRE(f.as_admin("PUT", "/api/v1/zones", "[]").status == 200);
  CHECK(test::json_body(f.get("/api/v1/zones"))["zones"].empty());
}

TEST_CASE("zones: writing needs an admin token", "[api.zones]") {
  ApiFixture f;
  CHECK(f.api.handle(test::request("PUT", "/api/v1/zones", {}, kDock)).status == 401);
  CHECK(f.api.handle(test::request("PUT", "/api/v1/zones", {}, kDock, test::bearer(f.reader))).status == 403);
  CHECK(test::json_body(f.get("/api/v1/zones"))["zones"].empty());
}

TEST_CASE("zone events: stored through the writer, paged oldest first with a cursor, filtered", "[store.zones]") {
  ApiFixture f;
  // 25 events of two tags in two zones; two share a ts (ordered by id).
  std::vector<zones::ZoneEvent> sent;
  for (int i = 0; i < 25; ++i) {
    const std::int64_t ts = 1'765'584'100'000 + (i == 7 ? 6 : i) * 1000;
    sent.push_back(event(i % 2 ? "T1" : "T0", i % 3 ? "dock" : "aisle", i % 2 == 0, ts));
    f.store.submit_zone_event(sent.back());
  }
  f.store.flush();
  CHECK(f.store.counters().written_zone_events == 25);

  std::vector<json> all;
  std::optional<std::string> cursor;
  int pages = 0;
  do {
    test::Query q = {{"limit", "10"}};
    if (cursor) q.push_back({"cursor", *cursor});
    const json page = test::json_body(f.get("/api/v1/zone-events", q));
    for (const auto& e : page["events"]) all.push_back(e);
    cursor = page["next_cursor"].is_null() ? std::nullopt : std::optional<std::string>(page["next_cursor"]);
    ++pages;
  } while (cursor && pages < 10);
  CHECK(pages == 3);
  REQUIRE(all.size() == 25);
  for (std::size_t i = 1; i < all.size(); ++i) {
    const auto a = std::make_pair(all[i - 1]["ts"].get<std::int64_t>(), all[i - 1]["id"].get<std::int64_t>());
    const auto b = std::make_pair(all[i]["ts"].get<std::int64_t>(), all[i]["id"].get<std::int64_t>());
    CHECK(a < b);
  }
  CHECK(all[0] == json{{"id", 1}, {"run", 1}, {"tag", "T0"}, {"zone", "aisle"}, {"event", "enter"},
                       {"t", 1'765'584'100.0}, {"ts", 1'765'584'100'000}});

  std::size_t t1_dock = 0;
  for (const auto& e : sent) t1_dock += e.tag == "T1" && e.zone == "dock";
  const json filtered = test::json_body(f.get("/api/v1/zone-events", {{"tag", "T1"}, {"zone", "dock"}}));
  CHECK(filtered["events"].size() == t1_dock);
  for (const auto& e : filtered["events"]) CHECK((e["tag"] == "T1" && e["zone"] == "dock"));
  const json window = test::json_body(f.get("/api/v1/zone-events", {{"from", "1765584103000"}, {"to", "1765584105000"}}));
  CHECK(window["events"].size() == 3);

  for (const auto& [k, v] : std::vector<std::pair<std::string, std::string>>{
           {"limit", "0"}, {"cursor", "nope"}, {"from", "yesterday"}, {"zone", ""}, {"source", "fused"}}) {
    const auto r = f.get("/api/v1/zone-events", {{k, v}});
    CHECK(r.status == 400);
    CHECK_THAT(r.body, Catch::Contains("(parameter: " + k + ")"));
  }
}

TEST_CASE("zone detector: fused ok fixes only; PUT exits reach the sink; occupants by zone id", "[store.zones]") {
  std::vector<zones::ZoneEvent> got;
  zones::ZoneSet set{0.0, {{"dock", "Dock", {{0, 0}, {1, 0}, {1, 1}, {0, 1}}, std::nullopt, std::nullopt}}};
  pipeline::ZoneDetector det(set, [&](const zones::ZoneEvent& e) { got.push_back(e); });
  server::FixRecord r;
  r.run_id = 2;
  r.tag = "T0";
  r.p = {0.5, 0.5, 0.3};
  r.source = fusion::FixSource::Uwb;
  det.on_fix(r);  // UWB-only: not the fused position
  r.source = fusion::FixSource::Fused;
  r.quality = fusion::FixQuality::Degraded;
  det.on_fix(r);
  r.quality = fusion::FixQuality::Reinit;
  det.on_fix(r);
  CHECK(got.empty());
  CHECK(det.counters().untrusted_fixes == 2);
  r.quality = fusion::FixQuality::Ok;
  r.t = 4.0;
  r.ts_ms = 77;
  det.on_fix(r);
  REQUIRE(got.size() == 1);
  CHECK(got[0].enter);
  CHECK(got[0].run == 2);
  CHECK(det.occupants() == std::map<std::string, std::vector<std::string>>{{"dock", {"T0"}}});
  det.replace({0.0, {}}, 1234);
  REQUIRE(got.size() == 2);
  CHECK_FALSE(got[1].enter);
  CHECK(got[1].ts == 1234);
  CHECK(got[1].t == 4.0);
  CHECK(det.occupants().empty());
  CHECK(det.counters().exits == 1);
}
