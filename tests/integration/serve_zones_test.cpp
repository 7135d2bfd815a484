// Zones through the real `uwbfuse serve --sim paper` (docs/api.md, "Zones"): a zone over the
// paper path's left column is PUT at start; the simulated tag walks through it, and the enter and
// the exit arrive on a stream subscribed to zone events only, among the fixes on a default stream,
// and in GET /api/v1/zone-events (paged one by one with the cursor, the same events); GET
// /api/v1/zones lists the occupant while inside and none after; GET /api/v1/zone-events.csv
// streams the same events as CSV, with the same filters. Bad bodies are 400s naming the field, a
// read token is refused (403), no token too (401); the bare list of zones is the zone set with
// the default dwell; /metrics counts the events. Every answer is checked against
// server/api/openapi.json by the client.
#include <catch2/catch.hpp>

#include <thread>

#include <nlohmann/json.hpp>

#include "loopback_client.h"
#include "server_process.h"

using namespace std::chrono_literals;
using nlohmann::json;
using uwbfuse::test::http_request;
using uwbfuse::test::ServerProcess;
using uwbfuse::test::TempDir;
using uwbfuse::test::WsClient;

namespace {

// The paper path's left column: its stops (0.3, 0.9) and (0.3, 0.6) inside (m).
const json kZones = json::parse(R"({"dwell_s":1,"zones":[{"id":"left","name":"Left column",
  "polygon":[[0.15,0.45],[0.45,0.45],[0.45,1.05],[0.15,1.05]],"z_min":null,"z_max":null}]})");

// RFC 4180 rows of a CSV without quoted cells (ids and numbers only here), CRLF-terminated.
std::vector<std::vector<std::string>> csv_rows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = text.find("\r\n", at);
    REQUIRE(end != std::string::npos);  // every row ends in CRLF
    std::vector<std::string> cells;
    const std::string line = text.substr(at, end - at);
    std::size_t from = 0;
    for (std::size_t comma; (comma = line.find(',', from)) != std::string::npos; from = comma + 1)
      cells.push_back(line.substr(from, comma - from));
    cells.push_back(line.substr(from));
    rows.push_back(std::move(cells));
    at = end + 2;
  }
  return rows;
}

json zone_message(WsClient& ws, std::chrono::seconds timeout) {
  for (;;) {
    const auto text = ws.read(timeout);
    REQUIRE(text);
    json m = json::parse(*text);
    if (m.is_object() && m["type"] == "zone") return m;
    REQUIRE(m.is_object());  // plain mode: no arrays
  }
}

}  // namespace

TEST_CASE("serve: zone enter and exit of the simulated tag, on the stream and in /zone-events", "[zones]") {
  TempDir dir("uwbfuse-zones");
  const std::string db = (dir.path / "z.db").string();
  const std::string admin = uwbfuse::test::create_token(UWBFUSE_BIN, db, "admin");
  const std::string reader = uwbfuse::test::create_token(UWBFUSE_BIN, db, "read");
  ServerProcess server(UWBFUSE_BIN, {"serve", "--listen", "127.0.0.1:0", "--db", db, "--sim", "paper", "--seed", "2",
                                     "--speed", "8"});
  const auto listening = server.wait_for("listening on http://127.0.0.1:", 20s);
  INFO(server.output());
  REQUIRE(listening);
  const int port = uwbfuse::test::port_from_listening_line(*listening);

  // The tag reaches the column about 38 s into the run (about 5 s at 8x): in time.
  const auto put = http_request(port, "PUT", "/api/v1/zones", admin, kZones.dump());
  INFO(put.body);
  REQUIRE(put.status == 200);
  CHECK(json::parse(put.body)["zones"][0]["occupants"] == json::array());

  WsClient zones_only(port, "/api/v1/stream?sources=zone");
  WsClient everything(port, "/api/v1/stream");

  const json enter = zone_message(zones_only, 40s);
  CHECK(enter["event"] == "enter");
  CHECK(enter["tag"] == "T0");
  CHECK(enter["zone"] == "left");
  CHECK(enter["run"] == 1);
  // While inside: the zone lists its occupant.
  CHECK(json::parse(http_request(port, "GET", "/api/v1/zones").body)["zones"][0]["occupants"] == json::array({"T0"}));
  // The default stream carries the same event among its fixes.
  const json seen = zone_message(everything, 10s);
  CHECK(seen == enter);

  const json exit = zone_message(zones_only, 40s);
  CHECK(exit["event"] == "exit");
  CHECK(exit["tag"] == "T0");
  // Two stops of 15 s inside: more than 25 s of the run's clock between them.
  CHECK(exit["t"].get<double>() - enter["t"].get<double>() > 25.0);
  CHECK(exit["ts"].get<std::int64_t>() > enter["ts"].get<std::int64_t>());
  CHECK(json::parse(http_request(port, "GET", "/api/v1/zones").body)["zones"][0]["occupants"] == json::array());

  // Stored (the batched writer commits within its batch time), then paged one event at a time.
  for (int i = 0; i < 50; ++i) {
    const auto all = json::parse(http_request(port, "GET", "/api/v1/zone-events").body);
    if (all["events"].size() >= 2) break;
    std::this_thread::sleep_for(100ms);
  }
  std::vector<json> pages;
  std::string cursor;
  for (int i = 0; i < 5; ++i) {
    const auto r = http_request(port, "GET", "/api/v1/zone-events?tag=T0&limit=1" + (cursor.empty() ? "" : "&cursor=" + cursor));
    REQUIRE(r.status == 200);
    const json page = json::parse(r.body);
    for (const auto& e : page["events"]) pages.push_back(e);
    if (page["next_cursor"].is_null()) break;
    cursor = page["next_cursor"];
  }
  REQUIRE(pages.size() == 2);
  for (std::size_t i = 0; i < 2; ++i) {
    json streamed = i == 0 ? enter : exit;
    streamed.erase("type");
    json stored = pages[i];
    stored.erase("id");
    CHECK(stored == streamed);
  }

  {  // the same events as CSV, every one in one answer; the filters as for the JSON
    const auto csv = http_request(port, "GET", "/api/v1/zone-events.csv");
    REQUIRE(csv.status == 200);
    CHECK(csv.content_type == "text/csv; charset=utf-8");
    CHECK_THAT(csv.header("Content-Disposition"), Catch::Contains("zone-events.csv"));
    const auto rows = csv_rows(csv.body);
    REQUIRE(rows.size() == 3);
    CHECK(rows[0] == std::vector<std::string>{"id", "run", "tag", "zone", "event", "t", "ts"});
    for (std::size_t i = 0; i < 2; ++i) {
      const json& e = pages[i];
      CHECK(rows[i + 1] == std::vector<std::string>{std::to_string(e["id"].get<std::int64_t>()), std::to_string(e["run"].get<std::int64_t>()),
                                                    e["tag"].get<std::string>(), e["zone"].get<std::string>(),
                                                    e["event"].get<std::string>(), rows[i + 1][5],
                                                    std::to_string(e["ts"].get<std::int64_t>())});
      CHECK(std::stod(rows[i + 1][5]) == e["t"].get<double>());  // shortest round-trip: the same double
    }
    const std::string enter_ts = std::to_string(pages[0]["ts"].get<std::int64_t>());
    CHECK(csv_rows(http_request(port, "GET", "/api/v1/zone-events.csv?zone=left&tag=T0&from=" + enter_ts + "&to=" + enter_ts).body).size() == 2);
    CHECK(csv_rows(http_request(port, "GET", "/api/v1/zone-events.csv?zone=elsewhere").body).size() == 1);  // the header alone
    const std::string first_cursor = json::parse(http_request(port, "GET", "/api/v1/zone-events?limit=1").body)["next_cursor"];
    const auto after = csv_rows(http_request(port, "GET", "/api/v1/zone-events.csv?cursor=" + first_cursor).body);
    REQUIRE(after.size() == 2);
    CHECK(after[1][4] == "exit");
    const auto limited = http_request(port, "GET", "/api/v1/zone-events.csv?limit=5");
    CHECK(limited.status == 400);
    CHECK_THAT(limited.body, Catch::Contains("limit does not apply to zone-events.csv"));
    CHECK(http_request(port, "GET", "/api/v1/zone-events.csv?zone=").status == 400);  // as for /zone-events
  }

  {  // validation and roles
    const auto bow = http_request(port, "PUT", "/api/v1/zones", admin,
                                  R"({"zones":[{"id":"x","name":"X","polygon":[[0,0],[1,1],[1,0],[0,1]]}]})");
    CHECK(bow.status == 400);
    CHECK_THAT(bow.body, Catch::Contains("zones[0].polygon: edges 0 and 2 cross"));
    const auto two = http_request(port, "PUT", "/api/v1/zones", admin, R"({"zones":[{"id":"x","name":"X","polygon":[[0,0],[1,1]]}]})");
    CHECK(two.status == 400);
    CHECK_THAT(two.body, Catch::Contains("zones[0].polygon: expected at least 3 points"));
    const auto nan = http_request(port, "PUT", "/api/v1/zones", admin, R"({"zones":[{"id":"x","name":"X","polygon":[[0,0],[1,0],[0,null]]}]})");
    CHECK(nan.status == 400);
    CHECK_THAT(nan.body, Catch::Contains("zones[0].polygon[2][1]: expected a number"));
    CHECK(http_request(port, "PUT", "/api/v1/zones", reader, kZones.dump()).status == 403);
    CHECK(http_request(port, "PUT", "/api/v1/zones", "", kZones.dump()).status == 401);
    const auto lim = http_request(port, "GET", "/api/v1/zone-events?limit=0");
    CHECK(lim.status == 400);
    CHECK_THAT(lim.body, Catch::Contains("(parameter: limit)"));
    // The bare list, as issue 17 writes it: checked the same way, with the same message.
    const auto bare_bow = http_request(port, "PUT", "/api/v1/zones", admin,
                                       R"([{"id":"x","name":"X","polygon":[[0,0],[1,1],[1,0],[0,1]]}])");
    CHECK(bare_bow.status == 400);
    CHECK(json::parse(bare_bow.body) == json::parse(bow.body));
    // None of the refused PUTs changed the zones.
    CHECK(json::parse(http_request(port, "GET", "/api/v1/zones").body)["zones"][0]["id"] == "left");
    const auto bare = http_request(port, "PUT", "/api/v1/zones", admin,
                                   R"([{"id":"dock","name":"Loading dock","polygon":[[2,2],[3,2],[3,3]],"z_min":null,"z_max":null}])");
    REQUIRE(bare.status == 200);
    const json now = json::parse(http_request(port, "GET", "/api/v1/zones").body);
    CHECK(now["dwell_s"] == 1.0);
    REQUIRE(now["zones"].size() == 1);
    CHECK(now["zones"][0]["id"] == "dock");
    CHECK(now["zones"][0]["polygon"] == json::parse("[[2,2],[3,2],[3,3]]"));
    const auto metrics = http_request(port, "GET", "/metrics");
    CHECK_THAT(metrics.body, Catch::Contains("uwbfuse_zone_events_total{event=\"enter\"} 1"));
    CHECK_THAT(metrics.body, Catch::Contains("uwbfuse_zone_events_total{event=\"exit\"} 1"));
  }
}
