#include "openapi_contract.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>
#include <mutex>
#include <stdexcept>

#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validator.hpp>

namespace uwbfuse::test {

using nlohmann::json;

namespace {

// OpenAPI 3.0 schema -> JSON Schema draft 7. `nullable: true` becomes a "null" type (or enum
// member, or an anyOf beside a $ref); annotations are dropped; with `closed`, an object schema
// that lists properties and says nothing of others allows no others. Members of an allOf stay
// open (a closed member would refuse the other members' fields).
json to_draft7(const json& s, bool closed) {
  if (!s.is_object()) return s;
  json out = json::object();
  for (const auto& [key, value] : s.items()) {
    if (key == "properties" && value.is_object()) {
      json props = json::object();
      for (const auto& [name, sub] : value.items()) props[name] = to_draft7(sub, closed);
      out[key] = std::move(props);
    } else if (key == "items" || key == "not" || (key == "additionalProperties" && value.is_object())) {
      out[key] = to_draft7(value, closed);
    } else if ((key == "allOf" || key == "anyOf" || key == "oneOf") && value.is_array()) {
      json list = json::array();
      for (const auto& sub : value) list.push_back(to_draft7(sub, closed && key != "allOf"));
      out[key] = std::move(list);
    } else if (key == "nullable" || key == "example" || key == "discriminator" || key == "xml" ||
               key == "externalDocs" || key == "deprecated" || key == "readOnly" || key == "writeOnly") {
      continue;
    } else {
      out[key] = value;
    }
  }
  if (closed && out.contains("properties") && !out.contains("additionalProperties")) out["additionalProperties"] = false;
  if (s.value("nullable", false)) {
    if (out.contains("$ref") || out.contains("allOf") || out.contains("oneOf") || out.contains("anyOf"))
      return json{{"anyOf", json::array({json{{"type", "null"}}, out})}};
    if (out.contains("type") && out["type"].is_string()) out["type"] = json::array({out["type"], "null"});
    if (out.contains("enum")) out["enum"].push_back(nullptr);
  }
  return out;
}

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

// "text/plain; version=0.0.4" -> "text/plain"
std::string media_type(std::string_view content_type) {
  const auto semi = content_type.find(';');
  std::string m = lower(content_type.substr(0, semi));
  while (!m.empty() && m.back() == ' ') m.pop_back();
  return m;
}

std::vector<std::string_view> segments(std::string_view path) {
  std::vector<std::string_view> out;
  std::size_t at = 0;
  while (at <= path.size()) {
    const auto slash = path.find('/', at);
    const auto end = slash == std::string_view::npos ? path.size() : slash;
    out.push_back(path.substr(at, end - at));
    if (slash == std::string_view::npos) break;
    at = slash + 1;
  }
  return out;
}

}  // namespace

struct OpenApiContract::Impl {
  json doc;
  json components;  // the document's components, translated, for the $refs of every schema
  mutable std::mutex mutex;
  mutable std::map<std::string, std::unique_ptr<valijson::Schema>> compiled;  // by schema text

  const valijson::Schema& schema_for(const json& openapi_schema) const {
    const std::string key = openapi_schema.dump();
    std::lock_guard<std::mutex> lock(mutex);
    auto& slot = compiled[key];
    if (!slot) {
      // $refs are JSON pointers from the root: the components ride along beside the schema.
      const json root{{"components", components}, {"allOf", json::array({to_draft7(openapi_schema, true)})}};
      auto schema = std::make_unique<valijson::Schema>();
      valijson::SchemaParser parser(valijson::SchemaParser::kDraft7);
      valijson::adapters::NlohmannJsonAdapter adapter(root);
      parser.populateSchema(adapter, *schema);
      slot = std::move(schema);
    }
    return *slot;
  }
};

OpenApiContract::OpenApiContract(json document) : impl_(std::make_unique<Impl>()) {
  impl_->doc = std::move(document);
  if (!impl_->doc.contains("paths") || !impl_->doc["paths"].is_object())
    throw std::invalid_argument("OpenAPI document without paths");
  const json& comps = impl_->doc.value("components", json::object());
  impl_->components = json::object();
  for (const auto& [kind, entries] : comps.items()) {
    if (kind != "schemas") {
      impl_->components[kind] = entries;
      continue;
    }
    json schemas = json::object();
    for (const auto& [name, schema] : entries.items()) schemas[name] = to_draft7(schema, true);
    impl_->components[kind] = std::move(schemas);
  }
}

OpenApiContract::~OpenApiContract() = default;

const OpenApiContract& OpenApiContract::project() {
  static const OpenApiContract contract([] {
    std::ifstream in(UWBFUSE_OPENAPI_JSON);
    if (!in) throw std::runtime_error(std::string("cannot read ") + UWBFUSE_OPENAPI_JSON);
    return json::parse(in);
  }());
  return contract;
}

const json& OpenApiContract::document() const { return impl_->doc; }

std::string OpenApiContract::path_template(std::string_view path) const {
  const auto want = segments(path);
  std::string templated;
  for (const auto& [tmpl, item] : impl_->doc["paths"].items()) {
    const auto have = segments(tmpl);
    if (have.size() != want.size()) continue;
    bool exact = true, match = true;
    for (std::size_t i = 0; i < have.size() && match; ++i) {
      const bool param = have[i].size() > 2 && have[i].front() == '{' && have[i].back() == '}';
      if (param) {
        exact = false;
        match = !want[i].empty();
      } else {
        match = have[i] == want[i];
      }
    }
    if (!match) continue;
    if (exact) return tmpl;
    if (templated.empty()) templated = tmpl;
  }
  return templated;
}

std::vector<std::string> OpenApiContract::violations_of(const json& value, const json& schema) const {
  const valijson::Schema& compiled = impl_->schema_for(schema);
  valijson::Validator validator;
  valijson::ValidationResults results;
  valijson::adapters::NlohmannJsonAdapter target(value);
  std::vector<std::string> out;
  if (validator.validate(compiled, target, &results)) return out;
  valijson::ValidationResults::Error e;
  while (results.popError(e)) {
    std::string where;
    for (const auto& c : e.context) where += c == "<root>" ? "$" : c;
    out.push_back(where + ": " + e.description);
  }
  if (out.empty()) out.push_back("$: does not match its schema");
  return out;
}

std::vector<std::string> OpenApiContract::violations(std::string_view method, std::string_view target, unsigned status,
                                                     std::string_view content_type, std::string_view body) const {
  const std::string path(target.substr(0, target.find('?')));
  const std::string what = std::string(method) + " " + path + " -> " + std::to_string(status);
  std::vector<std::string> out;
  const json error_schema{{"$ref", "#/components/schemas/Error"}};
  auto check_json = [&](const json& schema) {
    json value;
    try {
      value = json::parse(body);
    } catch (const json::exception& e) {
      out.push_back(what + ": the body is not JSON (" + e.what() + ")");
      return;
    }
    for (auto& v : violations_of(value, schema)) out.push_back(what + ": " + v);
  };

  const std::string tmpl = path_template(path);
  const std::string m = lower(method);
  const json* op = nullptr;
  if (!tmpl.empty()) {
    const json& item = impl_->doc["paths"][tmpl];
    if (item.contains(m)) op = &item[m];
    else if (m == "head" && item.contains("get")) op = &item["get"];
  }
  if (!op) {
    // Not an operation of the document: only an error in the error envelope may answer it.
    if (status < 400) out.push_back(what + ": the document has no " + std::string(method) + " " + path);
    else if (media_type(content_type) == "application/json") check_json(error_schema);
    else out.push_back(what + ": an error without the JSON error body (" + std::string(content_type) + ")");
    return out;
  }
  const json& responses = (*op)["responses"];
  const std::string code = std::to_string(status);
  const json* resp = responses.contains(code) ? &responses[code] : responses.contains("default") ? &responses["default"] : nullptr;
  if (!resp) {
    out.push_back(what + ": status " + code + " is not documented for " + std::string(method) + " " + tmpl);
    return out;
  }
  if (resp->contains("$ref")) {
    const std::string ref = (*resp)["$ref"];
    resp = &impl_->doc.at(json::json_pointer(ref.substr(1)));
  }
  if (!resp->contains("content")) {
    if (!body.empty() && m != "head") out.push_back(what + ": a body where the document says none");
    return out;
  }
  const std::string got = media_type(content_type);
  const json* media = nullptr;
  for (const auto& [type, entry] : (*resp)["content"].items())
    if (media_type(type) == got) media = &entry;
  if (!media) {
    out.push_back(what + ": content type '" + std::string(content_type) + "' is not documented");
    return out;
  }
  if (m == "head" || got != "application/json" || !media->contains("schema")) return out;
  check_json((*media)["schema"]);
  return out;
}

}  // namespace uwbfuse::test
