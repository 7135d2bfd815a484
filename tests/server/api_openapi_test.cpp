// The OpenAPI document against the real API: every documented GET answered by a real RestApi over a
// real SQLite store validates against its response schema (a JSON-schema subset validator: type,
// required, properties, items, enum, nullable, $ref, minimum/maximum, minLength/maxLength), every
// route RestApi answers is documented and every documented operation is answered.
#include <algorithm>
#include <cctype>
#include <set>

#include "api_test_util.h"

using namespace uwbfuse;
using namespace uwbfuse::server;
using nlohmann::json;
using test::ApiFixture;

namespace {

class Validator {
 public:
  explicit Validator(const json& doc) : doc_(doc) {}

  // Returns the violations ("" entries never); an empty list means valid.
  std::vector<std::string> validate(const json& value, const json& schema, const std::string& where = "$") const {
    std::vector<std::string> errs;
    check(value, schema, where, errs, 0);
    return errs;
  }

 private:
  const json& resolve(const json& schema) const {
    if (!schema.contains("$ref")) return schema;
    const std::string ref = schema["$ref"];
    REQUIRE(ref.rfind("#/", 0) == 0);
    return doc_.at(json::json_pointer(ref.substr(1)));
  }

  void check(const json& v, const json& schema_in, const std::string& where, std::vector<std::string>& errs,
             int depth) const {
    REQUIRE(depth < 32);
    const json& s = resolve(schema_in);
    if (v.is_null()) {
      if (!s.value("nullable", false) && s.contains("type")) errs.push_back(where + ": null but not nullable");
      return;
    }
    if (s.contains("type")) {
      const std::string t = s["type"];
      bool ok = false;
      if (t == "object") ok = v.is_object();
      else if (t == "array") ok = v.is_array();
      else if (t == "string") ok = v.is_string();
      else if (t == "integer") ok = v.is_number_integer();
      else if (t == "number") ok = v.is_number();
      else if (t == "boolean") ok = v.is_boolean();
      else FAIL("schema type " << t << " at " << where);
      if (!ok) {
        errs.push_back(where + ": expected " + t + ", got " + v.type_name());
        return;
      }
    }
    if (s.contains("enum")) {
      bool found = false;
      for (const auto& e : s["enum"]) found = found || e == v;
      if (!found) errs.push_back(where + ": " + v.dump() + " not in enum");
    }
    if (v.is_number()) {
      if (s.contains("minimum") && v.get<double>() < s["minimum"].get<double>()) errs.push_back(where + ": below minimum");
      if (s.contains("maximum") && v.get<double>() > s["maximum"].get<double>()) errs.push_back(where + ": above maximum");
    }
    if (v.is_string()) {
      const auto n = v.get<std::string>().size();
      if (s.contains("minLength") && n < s["minLength"].get<std::size_t>()) errs.push_back(where + ": too short");
      if (s.contains("maxLength") && n > s["maxLength"].get<std::size_t>()) errs.push_back(where + ": too long");
    }
    if (v.is_object()) {
      for (const auto& r : s.value("required", json::array()))
        if (!v.contains(r.get<std::string>())) errs.push_back(where + ": missing required " + r.get<std::string>());
      if (s.contains("properties"))
        for (const auto& [k, sub] : s["properties"].items())
          if (v.contains(k)) check(v[k], sub, where + "." + k, errs, depth + 1);
    }
    if (v.is_array() && s.contains("items"))
      for (std::size_t i = 0; i < v.size(); ++i)
        check(v[i], s["items"], where + "[" + std::to_string(i) + "]", errs, depth + 1);
  }

  const json& doc_;
};

json load_document(api::RestApi& a) {
  const auto r = a.handle(test::request("GET", "/api/v1/openapi.json"));
  REQUIRE(r.status == 200);
  return test::json_body(r);
}

std::string concrete_path(std::string path, std::int64_t run, std::int64_t point) {
  const auto at = path.find("{id}");
  if (at != std::string::npos) path.replace(at, 4, std::to_string(path.find("/runs/") != std::string::npos ? run : point));
  return path;
}

// Validates `r` against the document's response for (path, method, status).
void check_response(const Validator& v, const json& doc, const std::string& path, const std::string& method,
                    const HttpResponse& r) {
  INFO(method << " " << path << " -> " << r.status << " " << r.body.substr(0, 300));
  const json& responses = doc["paths"][path][method]["responses"];
  const std::string status = std::to_string(r.status);
  REQUIRE(responses.contains(status));
  const json& resp = responses[status];
  if (!resp.contains("content")) {
    CHECK(r.body.empty());
    return;
  }
  REQUIRE(resp["content"].size() == 1);
  const std::string type = resp["content"].begin().key();
  CHECK_THAT(r.content_type, Catch::StartsWith(type));
  if (type != "application/json") return;
  const json body = json::parse(r.body);
  const auto errs = v.validate(body, resp["content"][type]["schema"]);
  for (const auto& e : errs) FAIL_CHECK(e);
  CHECK(errs.empty());
}

}  // namespace

TEST_CASE("the validator itself rejects what it should", "[api.openapi]") {
  const json doc = {{"components", {{"schemas", {{"P", {{"type", "object"}, {"required", {"a"}},
                                                         {"properties", {{"a", {{"type", "integer"}}},
                                                                         {"b", {{"type", "string"}, {"enum", {"x", "y"}}}},
                                                                         {"c", {{"type", "number"}, {"nullable", true}}},
                                                                         {"d", {{"type", "array"}, {"items", {{"type", "number"}}}}}}}}}}}}}};
  Validator v(doc);
  const json ref = {{"$ref", "#/components/schemas/P"}};
  CHECK(v.validate(json{{"a", 1}, {"b", "x"}, {"c", nullptr}, {"d", {1, 2.5}}}, ref).empty());
  CHECK(v.validate(json{{"b", "x"}}, ref).size() == 1);          // required
  CHECK(v.validate(json{{"a", 1.5}}, ref).size() == 1);          // integer
  CHECK(v.validate(json{{"a", 1}, {"b", "z"}}, ref).size() == 1);  // enum
  CHECK(v.validate(json{{"a", nullptr}}, ref).size() == 1);      // not nullable
  CHECK(v.validate(json{{"a", 1}, {"d", {1, "2"}}}, ref).size() == 1);  // items
  CHECK(v.validate(json::array(), ref).size() == 1);             // type
}

TEST_CASE("every documented GET answers with a response that matches its schema", "[api.openapi]") {
  ApiFixture fx;
  // Give every table rows, so arrays are not vacuously valid.
  REQUIRE(fx.as_admin("POST", "/api/v1/runs/" + std::to_string(fx.run) + "/arrivals", R"({"tag":"T0","ref_point":2,"t":3.5})").status == 201);
  REQUIRE(fx.as_admin("POST", "/api/v1/runs/" + std::to_string(fx.run) + "/arrivals", R"({"tag":"T1","ref_point":1})").status == 201);
  const json doc = load_document(fx.api);
  CHECK(doc["openapi"].get<std::string>().rfind("3.", 0) == 0);
  Validator v(doc);
  int gets = 0;
  for (const auto& [path, item] : doc["paths"].items()) {
    if (!item.contains("get")) continue;
    ++gets;
    const std::string p = concrete_path(path, fx.run, 2);
    const auto r = fx.get(p);
    CHECK(r.status == 200);
    check_response(v, doc, path, "get", r);
    // Each one's documented 400: an unknown parameter.
    check_response(v, doc, path, "get", fx.get(p, {{"bogus", "1"}}));
  }
  CHECK(gets >= 14);
  // Non-empty shapes were really exercised.
  CHECK(test::json_body(fx.get("/api/v1/runs/" + std::to_string(fx.run) + "/arrivals"))["arrivals"].size() == 2);
  CHECK(test::json_body(fx.get("/api/v1/tags"))["tags"].size() == 2);
  // 404s are documented where they can happen.
  check_response(v, doc, "/api/v1/runs/{id}", "get", fx.get("/api/v1/runs/999"));
  check_response(v, doc, "/api/v1/reference-points/{id}", "get", fx.get("/api/v1/reference-points/999"));
  check_response(v, doc, "/api/v1/stats", "get", fx.get("/api/v1/stats", {{"run", "999"}}));
}

TEST_CASE("mutating operations answer with their documented schemas", "[api.openapi]") {
  ApiFixture fx;
  const json doc = load_document(fx.api);
  Validator v(doc);
  const std::string run = std::to_string(fx.run);
  check_response(v, doc, "/api/v1/anchors", "put",
                 fx.as_admin("PUT", "/api/v1/anchors", R"({"anchors":[{"id":"A0","x":0,"y":0,"z":0.3}]})"));
  check_response(v, doc, "/api/v1/reference-points", "post",
                 fx.as_admin("POST", "/api/v1/reference-points", R"({"name":"P3","x":1,"y":1,"z":0.3})"));
  check_response(v, doc, "/api/v1/reference-points/{id}", "put",
                 fx.as_admin("PUT", "/api/v1/reference-points/3", R"({"name":"P3b","x":1,"y":1.5,"z":0.3})"));
  check_response(v, doc, "/api/v1/reference-points/{id}", "delete", fx.as_admin("DELETE", "/api/v1/reference-points/3"));
  check_response(v, doc, "/api/v1/reference-points/{id}", "delete", fx.as_admin("DELETE", "/api/v1/reference-points/3"));
  check_response(v, doc, "/api/v1/runs/{id}/arrivals", "post",
                 fx.as_admin("POST", "/api/v1/runs/" + run + "/arrivals", R"({"tag":"T0","ref_point":1,"t":2})"));
  check_response(v, doc, "/api/v1/runs/{id}/arrivals", "post",
                 fx.as_admin("POST", "/api/v1/runs/" + run + "/arrivals", R"({"tag":"T0","ref_point":"1"})"));
  check_response(v, doc, "/api/v1/runs/{id}/stop", "post", fx.as_admin("POST", "/api/v1/runs/" + run + "/stop"));
  check_response(v, doc, "/api/v1/runs/{id}/stop", "post", fx.as_admin("POST", "/api/v1/runs/" + run + "/stop"));
  check_response(v, doc, "/api/v1/runs", "post", fx.as_admin("POST", "/api/v1/runs", R"({"name":"walk 2"})"));
  check_response(v, doc, "/api/v1/runs", "post", fx.api.handle(test::request("POST", "/api/v1/runs", {}, R"({"name":"x"})")));
  check_response(v, doc, "/api/v1/runs", "post",
                 fx.api.handle(test::request("POST", "/api/v1/runs", {}, R"({"name":"x"})", test::bearer(fx.reader))));
}

TEST_CASE("documented operations and answered routes are the same set", "[api.openapi]") {
  ApiFixture fx;
  const json doc = load_document(fx.api);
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
    const auto r = fx.as_admin(method, concrete_path(path, fx.run, 1), "{}");
    INFO(method << " " << path << " -> " << r.status << " " << r.body);
    CHECK(r.status != 404);
    CHECK(r.status != 405);
    check_response(Validator(doc), doc, path, [&] { std::string m = method; for (auto& c : m) c = static_cast<char>(std::tolower(c)); return m; }(), r);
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
