// docs/schemas/config.schema.json against the configuration reader itself: for every object the
// schema describes (the root and each `$defs` entry, named by its path), the fields the schema
// lists are exactly the fields parse_live_config accepts there. The reader says which those are
// when it meets an unknown one ("unknown field (accepted here: a, b, c)"), so each object is probed
// with one unknown field inside an otherwise valid document.
#include <catch2/catch.hpp>

#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "server/pipeline/live_config.h"

using nlohmann::json;

namespace {

json load_schema() {
  std::ifstream in(UWBFUSE_SOURCE_DIR "/docs/schemas/config.schema.json");
  REQUIRE(in);
  return json::parse(in);
}

// The smallest valid object where the reader needs required fields to get as far as the probed
// child. Keyed by the array or object segment of the path.
const std::map<std::string, json>& valid_members() {
  static const std::map<std::string, json> m{
      {"anchors[]", {{"id", "A0"}, {"x", 0.0}, {"y", 0.0}, {"z", 0.0}}},
      {"tags[]", {{"id", "T0"}}},
      {"reference_points[]", {{"x", 0.0}, {"y", 0.0}}},
      // An IMU parser: `calibration` is for IMU sources.
      {"sources[]", {{"parser", "sc-ahrs-100d2"}, {"transport", "file:/dev/null"}, {"tag", "T0"}}},
  };
  return m;
}

// A document with {"zz_probe": 1} at `path` (".tags[].lever_arm", ".antenna_delays.anchors.ID").
json probe_at(const std::string& path) {
  std::vector<std::string> segs;
  std::stringstream ss(path.substr(1));
  for (std::string s; std::getline(ss, s, '.');) segs.push_back(s);
  json leaf{{"zz_probe", 1}};
  for (auto it = segs.rbegin(); it != segs.rend(); ++it) {
    std::string seg = *it;
    const bool array = seg.size() > 2 && seg.compare(seg.size() - 2, 2, "[]") == 0;
    if (seg == "ID") seg = "X0";  // a device id of an id-keyed map
    json member = leaf;
    if (array) {
      const auto v = valid_members().find(seg);
      if (v != valid_members().end())
        for (const auto& [k, val] : v->second.items())
          if (!member.contains(k)) member[k] = val;
      leaf = json{{seg.substr(0, seg.size() - 2), json::array({member})}};
    } else {
      leaf = json{{seg, member}};
    }
  }
  return leaf;
}

std::set<std::string> accepted_by_reader(const json& doc) {
  try {
    (void)uwbfuse::pipeline::parse_live_config(doc, "probe.json");
  } catch (const uwbfuse::pipeline::ConfigError& e) {
    const std::string msg = e.what();
    INFO(doc.dump() << " -> " << msg);
    static const std::regex re(R"(zz_probe: unknown field \(accepted here: ([^)]*)\))");
    std::smatch m;
    REQUIRE(std::regex_search(msg, m, re));
    std::set<std::string> out;
    std::stringstream ss(m[1].str());
    for (std::string f; std::getline(ss, f, ',');) out.insert(f.substr(f.find_first_not_of(' ')));
    return out;
  }
  FAIL("the reader took an unknown field: " << doc.dump());
  return {};
}

std::set<std::string> listed_by_schema(const json& schema) {
  std::set<std::string> out;
  const json props = schema.value("properties", json::object());
  for (const auto& [k, v] : props.items()) out.insert(k);
  return out;
}

// "Path `.storage.retention.fixes, .storage.retention.measurements` (read by ..." -> both paths;
// "Path `.antenna_delays.anchors`, `.antenna_delays.tags` ..." -> both.
std::vector<std::string> paths_in(const std::string& description) {
  std::vector<std::string> out;
  if (description.rfind("Path ", 0) != 0) return out;
  const auto end = description.find(" (");
  static const std::regex re(R"(\.[A-Za-z_\[\].]+)");
  const std::string head = description.substr(0, end);
  for (std::sregex_iterator it(head.begin(), head.end(), re), e; it != e; ++it) out.push_back(it->str());
  return out;
}

}  // namespace

TEST_CASE("the configuration schema lists exactly the fields the reader accepts", "[config.schema]") {
  const json schema = load_schema();
  SECTION("the top level") {
    CHECK(listed_by_schema(schema) == accepted_by_reader(json{{"zz_probe", 1}}));
  }
  SECTION("every object of $defs, at each path it names") {
    int objects = 0;
    for (const auto& [name, def] : schema["$defs"].items()) {
      const auto paths = paths_in(def.value("description", ""));
      INFO("$defs/" << name << ": " << def.value("description", "").substr(0, 120));
      if (!def.contains("properties") || def["properties"].empty()) continue;  // maps, enums, `survey`
      REQUIRE_FALSE(paths.empty());
      for (const auto& p : paths) {
        INFO("path " << p);
        CHECK(listed_by_schema(def) == accepted_by_reader(probe_at(p)));
        ++objects;
      }
    }
    CHECK(objects >= 18);
  }
  SECTION("the probe itself: a field the reader does not know is named, with the list") {
    const auto got = accepted_by_reader(probe_at(".tags[].lever_arm"));
    CHECK(got == std::set<std::string>{"x", "y", "z"});
  }
}
