// The OpenAPI document against the real API: every documented GET answered by a real RestApi over a
// real SQLite store validates against its response schema (tests/contracts/openapi_contract.h:
// valijson, objects read as closed), every route RestApi answers is documented and every
// documented operation is answered.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <set>
#include <thread>

#include "api_test_util.h"
#include "openapi_contract.h"

using namespace uwbfuse;
using namespace uwbfuse::server;
using nlohmann::json;
using test::ApiFixture;
using test::OpenApiContract;

namespace {

json load_document(api::RestApi& a) {
  const auto r = a.handle(test::request("GET", "/api/v1/openapi.json"));
  REQUIRE(r.status == 200);
  return test::json_body(r);
}

// `n` Allan jobs on a few samples, each waited for: GET /api/v1/imu/jobs/1..n then answer 200.
void finish_imu_jobs(test::ApiFixture& fx, int n) {
  for (int i = 0; i < n; ++i) {
    REQUIRE(fx.as_admin("POST", "/api/v1/imu/allan", R"({"rates":"1\n2\n3\n2\n1\n","rate_hz":10})").status == 202);
    for (int k = 0; k < 500 && fx.imu_jobs.running(); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    REQUIRE_FALSE(fx.imu_jobs.running());
  }
}

std::string concrete_path(std::string path, std::int64_t run, std::int64_t point) {
  const auto at = path.find("{id}");
  if (at != std::string::npos) path.replace(at, 4, std::to_string(path.find("/runs/") != std::string::npos ? run : point));
  return path;
}

// `r` (the answer to `method target`, documented under `path`) against the document: its status
// documented for the operation itself (not only by the catch-all `default`), and the answer
// conforming to what that says.
void check_response(const OpenApiContract& c, const std::string& path, const std::string& method,
                    const std::string& target, const HttpResponse& r) {
  INFO(method << " " << target << " -> " << r.status << " " << r.body.substr(0, 300));
  CHECK(c.path_template(target.substr(0, target.find('?'))) == path);
  CHECK(c.document()["paths"][path][method]["responses"].contains(std::to_string(r.status)));
  for (const auto& v : c.violations(method, target, r.status, r.content_type, r.body)) FAIL_CHECK(v);
}

}  // namespace

TEST_CASE("the contract rejects what the document does not allow", "[api.openapi]") {
  const json doc = json::parse(R"({
    "openapi": "3.0.3",
    "paths": {
      "/p/{id}": {"get": {"responses": {
        "200": {"description": "", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/P"}}}},
        "204": {"description": ""},
        "default": {"$ref": "#/components/responses/Error"}}}},
      "/p/list": {"get": {"responses": {
        "200": {"description": "", "content": {"text/csv": {"schema": {"type": "string"}}}}}}}
    },
    "components": {
      "responses": {"Error": {"description": "", "content": {"application/json": {"schema": {"$ref": "#/components/schemas/Error"}}}}},
      "schemas": {
        "Error": {"type": "object", "required": ["error"], "properties": {"error": {"type": "object", "required": ["code"],
                  "properties": {"code": {"type": "string"}, "message": {"type": "string"}}}}},
        "P": {"type": "object", "required": ["a"], "properties": {
          "a": {"type": "integer", "minimum": 0},
          "b": {"type": "string", "enum": ["x", "y"]},
          "c": {"type": "number", "nullable": true},
          "d": {"type": "array", "items": {"type": "number"}},
          "e": {"type": "string", "enum": ["u"], "nullable": true},
          "f": {"allOf": [{"$ref": "#/components/schemas/Q"}], "nullable": true},
          "m": {"type": "object", "additionalProperties": {"type": "integer"}}}},
        "Q": {"type": "object", "properties": {"q": {"type": "integer"}}}
      }
    }
  })");
  const OpenApiContract c(doc);
  const json ref = {{"$ref", "#/components/schemas/P"}};
  const auto n = [&](const json& v) { return c.violations_of(v, ref).size(); };
  CHECK(n(json::parse(R"({"a":1,"b":"x","c":null,"d":[1,2.5],"e":null,"f":null,"m":{"k":3}})")) == 0);
  CHECK(n(json::parse(R"({"a":1,"c":2.5,"e":"u","f":{"q":1}})")) == 0);
  CHECK(n(json{{"b", "x"}}) > 0);                                  // required
  CHECK(n(json{{"a", 1.5}}) > 0);                                  // integer
  CHECK(n(json{{"a", -1}}) > 0);                                   // minimum
  CHECK(n(json{{"a", 1}, {"b", "z"}}) > 0);                        // enum
  CHECK(n(json{{"a", nullptr}}) > 0);                              // not nullable
  CHECK(n(json{{"a", 1}, {"e", "v"}}) > 0);                        // a nullable enum keeps its values
  CHECK(n(json{{"a", 1}, {"d", {1, "2"}}}) > 0);                   // items
  CHECK(n(json{{"a", 1}, {"zz", 1}}) > 0);                         // closed: a field the document does not name
  CHECK(n(json::parse(R"({"a":1,"f":{"q":"1"}})")) > 0);           // through allOf and nullable
  CHECK(n(json::parse(R"({"a":1,"m":{"k":"3"}})")) > 0);           // a map's values
  CHECK(n(json::array()) > 0);                                     // type
  // Whole answers.
  CHECK(c.path_template("/p/3") == "/p/{id}");
  CHECK(c.path_template("/p/list") == "/p/list");                  // an exact path wins over a template
  CHECK(c.path_template("/p/3/x").empty());
  CHECK(c.violations("GET", "/p/3?z=1", 200, "application/json", R"({"a":1})").empty());
  CHECK(c.violations("GET", "/p/3", 200, "application/json; charset=utf-8", R"({"a":1})").empty());
  CHECK_FALSE(c.violations("GET", "/p/3", 200, "application/json", R"({"a":"1"})").empty());
  CHECK(c.violations("GET", "/p/3", 200, "application/json", "not json").size() == 1);
  CHECK(c.violations("GET", "/p/3", 200, "text/html", R"({"a":1})").size() == 1);   // media type
  CHECK(c.violations("GET", "/p/3", 204, "", "").empty());
  CHECK(c.violations("GET", "/p/3", 204, "", "x").size() == 1);                     // no body documented
  CHECK(c.violations("GET", "/p/3", 429, "application/json", R"({"error":{"code":"rate_limited"}})").empty());
  CHECK(c.violations("GET", "/p/3", 429, "application/json", R"({"oops":1})").size() >= 1);
  CHECK(c.violations("GET", "/p/list", 400, "application/json", R"({"error":{"code":"x"}})").size() == 1);  // no default there
  CHECK(c.violations("GET", "/p/list", 200, "text/csv", "a,b\r\n").empty());
  CHECK(c.violations("PUT", "/p/3", 200, "application/json", R"({"a":1})").size() == 1);  // no such operation
  CHECK(c.violations("PUT", "/p/3", 405, "application/json", R"({"error":{"code":"x"}})").empty());
  CHECK(c.violations("GET", "/q", 200, "application/json", "{}").size() == 1);             // no such path
  CHECK(c.violations("GET", "/q", 404, "application/json", R"({"error":{"code":"not_found"}})").empty());
  CHECK(c.violations("GET", "/q", 404, "text/plain", "gone").size() == 1);
}

TEST_CASE("the served document is the project's file", "[api.openapi]") {
  ApiFixture fx;
  CHECK(load_document(fx.api) == OpenApiContract::project().document());
}

TEST_CASE("every documented GET answers with a response that matches its schema", "[api.openapi]") {
  ApiFixture fx;
  // Give every table rows, so arrays are not vacuously valid.
  REQUIRE(fx.as_admin("POST", "/api/v1/runs/" + std::to_string(fx.run) + "/arrivals", R"({"tag":"T0","ref_point":2,"t":3.5})").status == 201);
  REQUIRE(fx.as_admin("POST", "/api/v1/runs/" + std::to_string(fx.run) + "/arrivals", R"({"tag":"T1","ref_point":1})").status == 201);
  finish_imu_jobs(fx, 2);  // so GET /api/v1/imu/jobs/2 is a real one
  fx.store.put_floorplan({"image/png", std::string("\x89PNG\r\n\x1a\n", 8), "0", 0});  // GET /floorplan is 404 without
  const OpenApiContract c(load_document(fx.api));
  const json& doc = c.document();
  CHECK(doc["openapi"].get<std::string>().rfind("3.", 0) == 0);
  int gets = 0;
  for (const auto& [path, item] : doc["paths"].items()) {
    if (!item.contains("get")) continue;
    ++gets;
    const std::string p = concrete_path(path, fx.run, 2);
    const auto r = fx.get(p);
    CHECK(r.status == 200);
    check_response(c, path, "get", p, r);
    // Each one's documented 400: an unknown parameter.
    check_response(c, path, "get", p + "?bogus=1", fx.get(p, {{"bogus", "1"}}));
  }
  CHECK(gets >= 14);
  // Non-empty shapes were really exercised.
  CHECK(test::json_body(fx.get("/api/v1/runs/" + std::to_string(fx.run) + "/arrivals"))["arrivals"].size() == 2);
  CHECK(test::json_body(fx.get("/api/v1/tags"))["tags"].size() == 2);
  // 404s are documented where they can happen.
  check_response(c, "/api/v1/runs/{id}", "get", "/api/v1/runs/999", fx.get("/api/v1/runs/999"));
  check_response(c, "/api/v1/reference-points/{id}", "get", "/api/v1/reference-points/999", fx.get("/api/v1/reference-points/999"));
  check_response(c, "/api/v1/stats", "get", "/api/v1/stats?run=999", fx.get("/api/v1/stats", {{"run", "999"}}));
}

TEST_CASE("mutating operations answer with their documented schemas", "[api.openapi]") {
  ApiFixture fx;
  const OpenApiContract c(load_document(fx.api));
  const std::string run = std::to_string(fx.run);
  const auto admin = [&](const std::string& method, const std::string& path, const std::string& target,
                         const std::string& body = "") {
    std::string m = method;
    for (auto& ch : m) ch = static_cast<char>(std::tolower(ch));
    check_response(c, path, m, target, fx.as_admin(method, target, body));
  };
  admin("PUT", "/api/v1/anchors", "/api/v1/anchors", R"({"anchors":[{"id":"A0","x":0,"y":0,"z":0.3}]})");
  admin("POST", "/api/v1/reference-points", "/api/v1/reference-points", R"({"name":"P3","x":1,"y":1,"z":0.3})");
  admin("PUT", "/api/v1/reference-points/{id}", "/api/v1/reference-points/3", R"({"name":"P3b","x":1,"y":1.5,"z":0.3})");
  admin("DELETE", "/api/v1/reference-points/{id}", "/api/v1/reference-points/3");
  admin("DELETE", "/api/v1/reference-points/{id}", "/api/v1/reference-points/3");
  admin("POST", "/api/v1/runs/{id}/arrivals", "/api/v1/runs/" + run + "/arrivals", R"({"tag":"T0","ref_point":1,"t":2})");
  admin("POST", "/api/v1/runs/{id}/arrivals", "/api/v1/runs/" + run + "/arrivals", R"({"tag":"T0","ref_point":"1"})");
  admin("POST", "/api/v1/runs/{id}/stop", "/api/v1/runs/" + run + "/stop");
  admin("POST", "/api/v1/runs/{id}/stop", "/api/v1/runs/" + run + "/stop");
  admin("POST", "/api/v1/runs", "/api/v1/runs", R"({"name":"walk 2"})");
  admin("POST", "/api/v1/imu/allan", "/api/v1/imu/allan", R"({"rates":"1\n2\n3\n","rate_hz":10})");
  check_response(c, "/api/v1/runs", "post", "/api/v1/runs",
                 fx.api.handle(test::request("POST", "/api/v1/runs", {}, R"({"name":"x"})")));
  check_response(c, "/api/v1/runs", "post", "/api/v1/runs",
                 fx.api.handle(test::request("POST", "/api/v1/runs", {}, R"({"name":"x"})", test::bearer(fx.reader))));
}

TEST_CASE("documented operations and answered routes are the same set", "[api.openapi]") {
  ApiFixture fx;
  finish_imu_jobs(fx, 1);
  fx.store.put_floorplan({"image/png", std::string("\x89PNG\r\n\x1a\n", 8), "0", 0});  // GET /floorplan is 404 without
  const OpenApiContract c(load_document(fx.api));
  const json& doc = c.document();
  std::set<std::pair<std::string, std::string>> documented, answered;
  for (const auto& [path, item] : doc["paths"].items())
    for (const auto& [method, op] : item.items()) {
      std::string m = method;
      std::transform(m.begin(), m.end(), m.begin(), ::toupper);
      documented.emplace(m, path);
      // Each operation names every path parameter its path has, and documents 400 and 401.
      if (path.find("{id}") != std::string::npos) {
        bool has = false;
        for (const auto& prm : op["parameters"]) has = has || (prm["in"] == "path" && prm["name"] == "id");
        CHECK(has);
      }
      CHECK(op["responses"].contains("400"));
      CHECK(op["responses"].contains("401"));
    }
  for (const auto& r : api::RestApi::routes()) answered.emplace(r.method, r.path);
  CHECK(documented == answered);
  // And RestApi really answers each (not 404/405), with an admin token.
  // DELETE last, so the point it removes is still there for the other operations.
  std::vector<std::pair<std::string, std::string>> order(documented.begin(), documented.end());
  std::stable_partition(order.begin(), order.end(), [](const auto& op) { return op.first != "DELETE"; });
  for (const auto& [method, path] : order) {
    const std::string target = concrete_path(path, fx.run, 1);
    const auto r = fx.as_admin(method, target, "{}");
    INFO(method << " " << path << " -> " << r.status << " " << r.body);
    CHECK(r.status != 404);
    CHECK(r.status != 405);
    std::string m = method;
    for (auto& ch : m) ch = static_cast<char>(std::tolower(ch));
    check_response(c, path, m, target, r);
  }
  // Something undocumented is a 404.
  CHECK(fx.get("/api/v1/tokens").status == 404);
}

namespace {

// Every `required` and `enum` array in the document, with where it is.
void collect_lists(const json& node, const std::string& where, std::vector<std::pair<std::string, const json*>>& out) {
  if (node.is_object()) {
    for (const auto& [k, v] : node.items()) {
      if ((k == "required" || k == "enum") && v.is_array()) out.emplace_back(where + "." + k, &v);
      collect_lists(v, where + "." + k, out);
    }
  } else if (node.is_array()) {
    for (std::size_t i = 0; i < node.size(); ++i) collect_lists(node[i], where + "[" + std::to_string(i) + "]", out);
  }
}

}  // namespace

TEST_CASE("the document keeps OpenAPI 3.0's rules the response validator does not check", "[api.openapi]") {
  ApiFixture fx;
  const json doc = load_document(fx.api);
  // OpenAPI 3.0 (JSON Schema draft 5): `required` and `enum` need at least one element; a schema
  // with nothing required leaves `required` out.
  std::vector<std::pair<std::string, const json*>> lists;
  collect_lists(doc, "$", lists);
  CHECK(lists.size() > 20);
  for (const auto& [where, list] : lists) {
    INFO(where);
    CHECK_FALSE(list->empty());
  }
  // The fix's quality: the engine's three names, required in every FIX.
  const json& fix = doc["components"]["schemas"]["Fix"];
  std::vector<std::string> names;
  for (const auto q : store::kFixQualities) names.emplace_back(fusion::to_string(q));
  CHECK(fix["properties"]["quality"]["enum"].get<std::vector<std::string>>() == names);
  const auto required = fix["required"].get<std::vector<std::string>>();
  CHECK(std::find(required.begin(), required.end(), "quality") != required.end());
}
