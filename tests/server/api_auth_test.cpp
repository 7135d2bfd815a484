// API tokens and their enforcement by RestApi: only the hash is stored, every mutating route needs
// admin, read access optionally needs read, 401 with WWW-Authenticate, 403 for a low role,
// revocation takes effect at once, ?token= works like the header.
#include <algorithm>
#include <set>

#include "api_test_util.h"
#include "server/api/crypto.h"

using namespace uwbfuse;
using namespace uwbfuse::server;
using api::Role;
using nlohmann::json;
using test::ApiFixture;
using test::bearer;
using test::request;

namespace {

std::string header(const HttpResponse& r, const std::string& name) {
  for (const auto& [k, v] : r.headers)
    if (k == name) return v;
  return "";
}

// A concrete request for each route: ids filled in with existing rows, a valid body where needed.
HttpRequest concrete(const api::RouteInfo& route, std::int64_t run) {
  std::string path = route.path;
  const auto at = path.find("{id}");
  if (at != std::string::npos)
    path.replace(at, 4, std::to_string(path.find("/runs/") != std::string::npos ? run : 1));
  std::string body;
  if (path.ends_with("/arrivals")) body = R"({"tag":"T0","ref_point":1})";
  else if (path.ends_with("/reference-points") || path.find("/reference-points/") != std::string::npos)
    body = R"({"name":"P9","x":1,"y":2,"z":0.3})";
  else if (path.ends_with("/anchors")) body = R"({"anchors":[{"id":"A0","x":0,"y":0,"z":0.3}]})";
  else if (path.ends_with("/runs")) body = R"({"name":"walk"})";
  else if (path.ends_with("/antenna-delays")) body = R"({"tags":{"T0":{"delta_m":0.1}}})";
  else if (path.ends_with("/calibration/tag-delay")) body = R"({"tag":"T0","point":1})";
  else if (path.ends_with("/imu/calibration")) body = R"({"acc":"0 1 2 3\n0.01 1 2 3\n","gyro":"0 1 2 3\n0.01 1 2 3\n"})";
  else if (path.ends_with("/imu/allan")) body = R"({"rates":"1\n2\n3\n","rate_hz":10})";
  else if (path.ends_with("/zones")) body = R"({"zones":[{"id":"dock","name":"Dock","polygon":[[0,0],[1,0],[0,1]]}]})";
  else if (path.ends_with("/floorplan/placement")) body = R"({"origin":{"x":0,"y":0},"metres_per_pixel":0.01,"rotation_deg":0})";
  auto r = request(route.method, path, {}, body);
  if (path.ends_with("/floorplan")) {
    r.body = std::string("\x89PNG\r\n\x1a\n", 8);
    r.content_type = "image/png";
  }
  return r;
}

}  // namespace

TEST_CASE("generated tokens: prefix, 32 random bytes in base64url, all different", "[api.auth]") {
  std::set<std::string> seen;
  for (int i = 0; i < 200; ++i) {
    const std::string t = api::generate_token();
    REQUIRE(t.rfind("uwbf_", 0) == 0);
    CHECK(t.size() == 5 + 43);  // ceil(256 / 6) characters, unpadded
    for (char c : t.substr(5)) CHECK((std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_'));
    seen.insert(t);
  }
  CHECK(seen.size() == 200);
}

TEST_CASE("only the SHA-256 of a token is stored", "[api.auth]") {
  test::TempDir dir;
  store::SqliteStore store(test::options_for(dir));
  const auto t = api::create_token(store, Role::admin, "ops laptop");
  test::RawDb raw(dir.file("test.db"));
  CHECK(raw.scalar("SELECT COUNT(*) FROM api_tokens") == 1);
  const auto rows = store.tokens();
  REQUIRE(rows.size() == 1);
  CHECK(rows[0].hash == api::sha256_hex(t.token));
  CHECK(rows[0].role == "admin");
  CHECK(rows[0].name == "ops laptop");
  CHECK_FALSE(rows[0].last_used_ts);
  // The secret appears nowhere in the database file.
  const std::string suffix = t.token.substr(5, 20);
  CHECK(raw.scalar("SELECT COUNT(*) FROM api_tokens WHERE instr(hash || name || role, '" + suffix + "') > 0") == 0);
  CHECK_THROWS_AS(api::create_token(store, Role::read, std::string(65, 'n')), std::invalid_argument);
  CHECK_THROWS_AS(api::create_token(store, Role::read, "tab\there"), std::invalid_argument);
}

TEST_CASE("bearer parsing", "[api.auth]") {
  CHECK(api::bearer_token("Bearer uwbf_x") == std::optional<std::string_view>("uwbf_x"));
  CHECK(api::bearer_token("bearer   uwbf_x  ") == std::optional<std::string_view>("uwbf_x"));
  CHECK_FALSE(api::bearer_token("Basic dXNlcjpwdw=="));
  CHECK_FALSE(api::bearer_token("Bearer"));
  CHECK_FALSE(api::bearer_token("Bearer    "));
  CHECK_FALSE(api::bearer_token("Bearerx uwbf_x"));
}

TEST_CASE("authenticate: valid, wrong, revoked; last use recorded", "[api.auth]") {
  ApiFixture fx;
  CHECK(fx.api.authenticate(fx.admin) == Role::admin);
  CHECK(fx.api.authenticate(fx.reader) == Role::read);
  std::string wrong = fx.admin;
  wrong.back() = wrong.back() == 'A' ? 'B' : 'A';
  CHECK_FALSE(fx.api.authenticate(wrong));
  CHECK_FALSE(fx.api.authenticate(""));
  CHECK_FALSE(fx.api.authenticate(fx.admin.substr(5)));        // without the prefix
  CHECK_FALSE(fx.api.authenticate(std::string(10'000, 'u')));  // junk of any size is just refused
  const auto rows = fx.store.tokens();
  REQUIRE(rows.size() == 2);
  CHECK(rows[0].last_used_ts);
  // Revoked through the store, as `uwbfuse token revoke` does from another process.
  REQUIRE(fx.store.revoke_token(rows[0].id));
  CHECK_FALSE(fx.store.revoke_token(rows[0].id));
  CHECK_FALSE(fx.api.authenticate(fx.admin));
  CHECK(fx.api.authenticate(fx.reader) == Role::read);
}

TEST_CASE("every mutating route needs admin: 401 without a token, 403 with read", "[api.auth]") {
  int mutating = 0;
  for (const auto& route : api::RestApi::routes()) {
    if (route.method == "GET") continue;
    ++mutating;
    ApiFixture fx;  // fresh per route, so each admin request finds its run running and point present
    HttpRequest r = concrete(route, fx.run);
    INFO(route.method << " " << r.path);
    const auto none = fx.api.handle(r);
    CHECK(none.status == 401);
    CHECK(test::json_body(none)["error"]["code"] == "unauthorized");
    CHECK_THAT(header(none, "WWW-Authenticate"), Catch::StartsWith("Bearer"));
    r.authorization = bearer(fx.reader);
    const auto low = fx.api.handle(r);
    CHECK(low.status == 403);
    CHECK(test::json_body(low)["error"]["code"] == "forbidden");
    CHECK_THAT(test::json_body(low)["error"]["message"].get<std::string>(), Catch::Contains("admin"));
    r.authorization = bearer(fx.admin);
    const auto ok = fx.api.handle(r);
    // Past the role check: a fresh server has no survey to cancel or apply, no finished
    // calibration to apply (409).
    if (r.path == "/api/v1/survey/apply" || (r.path == "/api/v1/survey" && route.method == "DELETE") ||
        r.path.ends_with("/tag-delay/apply"))
      CHECK(ok.status == 409);
    else
      CHECK(ok.status < 300);
  }
  // PUT anchors, restore a version; POST, PUT, DELETE reference points; POST runs, stop, arrivals;
  // POST, DELETE survey, apply it; PUT antenna delays; POST tag-delay calibration, apply; PUT zones;
  // PUT the floor plan and its placement; POST the IMU calibration and Allan jobs.
  CHECK(mutating == 19);
}

TEST_CASE("reads are open by default; a presented token is still checked", "[api.auth]") {
  ApiFixture fx;
  CHECK(fx.get("/api/v1/runs").status == 200);
  CHECK(fx.api.handle(request("GET", "/api/v1/runs", {}, "", bearer(fx.reader))).status == 200);
  const auto stale = fx.api.handle(request("GET", "/api/v1/runs", {}, "", bearer("uwbf_nottherealone")));
  CHECK(stale.status == 401);
  CHECK_THAT(header(stale, "WWW-Authenticate"), Catch::Contains("invalid_token"));
  const auto basic = fx.api.handle(request("GET", "/api/v1/runs", {}, "", "Basic dXNlcjpwdw=="));
  CHECK(basic.status == 401);
  CHECK_FALSE(fx.api.authorize_stream(request("GET", "/api/v1/stream")).refused);
}

TEST_CASE("require_read_token: reads need read or admin, by header or ?token=", "[api.auth]") {
  ApiFixture fx(api::RestApiOptions{.require_read_token = true});
  const auto none = fx.get("/api/v1/fixes", {{"limit", "5"}});
  CHECK(none.status == 401);
  CHECK(header(none, "WWW-Authenticate") == "Bearer realm=\"uwbfuse\"");
  CHECK(fx.api.handle(request("GET", "/api/v1/fixes", {{"limit", "5"}}, "", bearer(fx.reader))).status == 200);
  CHECK(fx.api.handle(request("GET", "/api/v1/fixes", {{"limit", "5"}}, "", bearer(fx.admin))).status == 200);
  // ?token= is taken out before the endpoint validates its parameters.
  const auto by_query = fx.get("/api/v1/fixes", {{"limit", "5"}, {"token", fx.reader}});
  CHECK(by_query.status == 200);
  CHECK(test::json_body(by_query)["fixes"].size() == 5);
  CHECK(fx.get("/api/v1/fixes", {{"token", fx.reader}, {"token", fx.reader}}).status == 400);
  CHECK(fx.get("/metrics", {{"token", "uwbf_wrong"}}).status == 401);
  // The WebSocket upgrade check.
  const auto ws = fx.api.authorize_stream(request("GET", "/api/v1/stream"));
  REQUIRE(ws.refused);
  CHECK(ws.refused->status == 401);
  CHECK(ws.token_id == 0);
  // An allowed stream names its token, so that it can be closed when that token is revoked.
  const auto by_reader = fx.api.authorize_stream(request("GET", "/api/v1/stream", {{"token", fx.reader}}));
  CHECK_FALSE(by_reader.refused);
  const auto by_admin = fx.api.authorize_stream(request("GET", "/api/v1/stream", {}, "", bearer(fx.admin)));
  CHECK_FALSE(by_admin.refused);
  CHECK(by_reader.token_id > 0);
  CHECK(by_admin.token_id > 0);
  CHECK(by_reader.token_id != by_admin.token_id);
  auto allowed = fx.api.stream_token_ids();
  CHECK(std::is_sorted(allowed.begin(), allowed.end()));
  CHECK(std::count(allowed.begin(), allowed.end(), by_reader.token_id) == 1);
  REQUIRE(fx.store.revoke_token(by_reader.token_id));
  allowed = fx.api.stream_token_ids();
  CHECK(std::count(allowed.begin(), allowed.end(), by_reader.token_id) == 0);
  CHECK(std::count(allowed.begin(), allowed.end(), by_admin.token_id) == 1);
  // 401/403 are counted for /metrics.
  const std::string m = fx.api.handle(request("GET", "/metrics", {}, "", bearer(fx.admin))).body;
  CHECK_THAT(m, Catch::Contains("uwbfuse_api_auth_refused_total{status=\"401\"} 2"));
}
