#include <cctype>
#include "server/pipeline/live_config.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "drivers/parsers/parser_registry.h"
#include "drivers/sim/paper_devices.h"
#include "fusion/engine/tag_config.h"
#include "drivers/transport/transport_spec.h"
#include "server/pipeline/anchor_monitor_config.h"
#include "server/pipeline/config_fields.h"
#include "server/text/utf8.h"

namespace uwbfuse::pipeline {

namespace {

using nlohmann::json;
using config_fields::fail;
using config_fields::Fields;

// Ids as the REST API accepts them: 1..16 printable characters, no spaces.
void check_id(const std::string& id, const std::string& field) {
  bool ok = !id.empty() && id.size() <= 16;
  for (const unsigned char c : id) ok = ok && c > 0x20 && c < 0x7f;
  if (!ok) fail(field, "must be 1 to 16 printable characters without spaces, got \"" + id + "\"");
}

constexpr double kMaxCoord = 10000.0;  // m
constexpr double kMaxAnchorSigma = 100.0;  // m: an anchor position's 1-sigma (anchors[].sigma)

fusion::Vec3 read_point(const Fields& f, bool z_required) {
  return {f.number("x", 0, -kMaxCoord, kMaxCoord, true), f.number("y", 0, -kMaxCoord, kMaxCoord, true),
          f.number("z", 0, -kMaxCoord, kMaxCoord, z_required)};
}

SourceRole role_of_parser(const std::string& parser) {
  if (parser == "trek1000" || parser == "dwm1001" || parser == "raw-twr") return SourceRole::Uwb;
  if (parser == "sc-ahrs-100d2" || parser == "witmotion") return SourceRole::Imu;
  return SourceRole::Any;
}

std::string known_parsers() {
  std::string list;
  for (const auto& info : drivers::parser_infos()) list += (list.empty() ? "" : ", ") + std::string(info.name);
  return list;
}

// "anchor_plane_side": "floor" | "below" | "above"; nullopt when not given.
std::optional<fusion::PlaneSide> plane_side(const Fields& f, const std::string& key) {
  if (!f.has(key)) return std::nullopt;
  const std::string v = f.text(key, "");
  if (const auto side = parse_plane_side(v)) return side;
  fail(f.field(key), std::string("one of ") + kPlaneSideNames + "; got \"" + v + "\"");
}

// "P1", "P2", ... (appended, not `"P" + to_string`, which trips GCC 12's -Wrestrict false positive)
std::string point_name(std::size_t index) {
  std::string name = "P";
  name += std::to_string(index + 1);
  return name;
}

}  // namespace

const char* to_string(SourceRole r) {
  switch (r) {
    case SourceRole::Uwb: return "uwb";
    case SourceRole::Imu: return "imu";
    case SourceRole::Any: return "any";
  }
  return "?";
}

LiveConfig default_live_config() {
  LiveConfig c;
  const drivers::sim::PaperDevices paper;
  c.anchors = paper.anchor_positions();
  for (const auto& p : paper.reference_points()) c.reference_points.push_back({point_name(c.reference_points.size()), p});
  c.tags = {"T0"};
  return c;
}

fusion::TagConfig site_tag_config(const LiveConfig& c, fusion::TagConfig base) {
  base.anchor_plane_side = c.anchor_plane_side;
  base.floor_z = c.floor_z;
  return base;
}

std::map<std::string, fusion::TagConfig> listed_tag_configs(const LiveConfig& c, const fusion::TagConfig& site) {
  std::map<std::string, fusion::TagConfig> out;
  for (const auto& tag : c.tags) {
    const auto s = c.tag_settings.find(tag);
    out.emplace(tag, s == c.tag_settings.end() ? site : apply(s->second, site));
  }
  return out;
}

void check_source(const SourceConfig& s, const std::string& field) {
  check_id(s.name, field + ".name");
  if (!drivers::find_parser_info(s.parser))
    fail(field + ".parser", "unknown parser \"" + s.parser + "\" (accepted: " + known_parsers() + ")");
  drivers::transport::TransportSpec spec;
  try {
    spec = drivers::transport::parse_transport_spec(s.transport);
  } catch (const drivers::transport::TransportError& e) {
    fail(field + ".transport", e.what());
  }
  if (spec.kind == drivers::transport::TransportSpec::Kind::File && spec.file.pace_by_device_time &&
      drivers::find_parser_info(s.parser)->time == drivers::TimeBase::Arrival)
    fail(field + ".transport", "pace=device needs messages with their own timestamps, and " + s.parser +
                                   " sends none: use ?rate=BYTES_PER_S instead");
  check_id(s.tag, field + ".tag");
  const SourceRole parser_role = role_of_parser(s.parser);
  if (s.role != SourceRole::Any && parser_role != SourceRole::Any && s.role != parser_role)
    fail(field, "\"" + s.parser + "\" is a" + (parser_role == SourceRole::Imu ? "n IMU" : " UWB") + " parser; give it with --" +
                    to_string(parser_role));
  if (s.rate_hz != 0 && s.parser != "sc-ahrs-100d2")
    fail(field + ".rate_hz", "only the sc-ahrs-100d2 parser can set its output rate");
  if (s.acc_calib.empty() != s.gyro_calib.empty())
    fail(field + ".calibration", "give both the accelerometer and the gyroscope file (or a folder holding acc.calib and gyro.calib)");
  if (!s.acc_calib.empty() && !is_imu_parser(s.parser))
    fail(field + ".calibration", "only IMU sources (sc-ahrs-100d2, witmotion) take a calibration");
}

bool is_imu_parser(const std::string& parser) { return role_of_parser(parser) == SourceRole::Imu; }

void set_default_calibration_dir(LiveConfig& c, const std::string& dir) {
  const std::filesystem::path d(dir);
  for (auto& s : c.sources)
    if (is_imu_parser(s.parser) && s.acc_calib.empty()) {
      s.acc_calib = (d / "acc.calib").string();
      s.gyro_calib = (d / "gyro.calib").string();
    }
}

void check_live_config(const LiveConfig& c, const std::string& origin) {
  const std::string pre = origin.empty() ? "" : origin + ": ";
  if (c.anchors.empty()) fail(pre + "anchors", "at least one anchor is needed");
  std::set<std::string> ids;
  for (std::size_t i = 0; i < c.anchors.size(); ++i)
    if (!ids.insert(c.anchors[i].id).second) fail(pre + "anchors[" + std::to_string(i) + "].id", "\"" + c.anchors[i].id + "\" given twice");
  std::set<std::string> tags(c.tags.begin(), c.tags.end());
  if (tags.size() != c.tags.size()) fail(pre + "tags", "a tag id is given twice");
  std::set<std::string> names;
  std::map<std::string, std::pair<std::string, std::string>> calibration_of_tag;  // one IMU calibration per tag
  for (std::size_t i = 0; i < c.sources.size(); ++i) {
    const auto& s = c.sources[i];
    const std::string field = pre + "sources[" + std::to_string(i) + "]";
    check_source(s, field);
    if (!names.insert(s.name).second) fail(field + ".name", "\"" + s.name + "\" is used by another source");
    if (is_imu_parser(s.parser)) {
      const auto files = std::make_pair(s.acc_calib, s.gyro_calib);
      const auto [it, fresh] = calibration_of_tag.emplace(s.tag, files);
      if (!fresh && it->second != files)
        fail(field + ".calibration", "tag " + s.tag + " already has an IMU with another calibration; one calibration per tag");
    }
    const bool uses_tag = s.parser == "sc-ahrs-100d2" || s.parser == "witmotion" || s.parser == "dwm1001";
    if (uses_tag && !tags.count(s.tag)) {
      std::string list;
      for (const auto& t : c.tags) list += (list.empty() ? "" : ", ") + t;
      fail(field + ".tag", "\"" + s.tag + "\" is not one of the tags (" + list + "); add it to \"tags\"");
    }
  }
}

std::string site_name_problem(const std::string& site) {
  if (site.empty() || site.size() > 64) return "must be 1 to 64 characters";
  for (const char ch : site)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.'))
      return "'" + site + "': only letters, digits, '-', '_' and '.' (it is one MQTT topic level)";
  return {};
}

LiveConfig parse_live_config(const json& doc, const std::string& origin) {
  const std::string pre = origin.empty() ? "" : origin + ": ";
  LiveConfig c = default_live_config();
  const Fields top(doc, origin.empty() ? "" : origin + ":", {"version", "anchors", "tags", "reference_points", "sources",
                                                             "reconnect", "queue", "reorder", "listen", "db", "mqtt", "site", "shard", "noise",
                                                             "storage", "http", "anchor_plane_side", "floor_z",
                                                             "survey", "anchor_monitor", "antenna_delays"});
  auto at_top = [&](const std::string& key) { return pre + key; };
  if (top.has("version") && top.integer("version", 1, 1, 1) != 1) fail(at_top("version"), "must be 1");
  if (const auto side = plane_side(top, "anchor_plane_side")) c.anchor_plane_side = *side;
  c.floor_z = top.number("floor_z", c.floor_z, -kMaxHeight, kMaxHeight);
  if (top.has("anchors")) {
    c.anchors.clear();
    const json& list = top.array("anchors");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string path = at_top("anchors[" + std::to_string(i) + "]");
      const Fields f(list[i], path, {"id", "x", "y", "z", "sigma"});
      drivers::AnchorPosition a;
      a.id = f.text("id", "", true);
      check_id(a.id, f.field("id"));
      a.p = read_point(f, true);
      if (f.has("sigma")) {  // the position's 1-sigma per axis, m (`uwbfuse survey` writes it)
        const Fields s(f.at("sigma"), f.field("sigma"), {"x", "y", "z"});
        c.anchor_sigma[a.id] = fusion::Vec3{s.number("x", 0, 0, kMaxAnchorSigma, true), s.number("y", 0, 0, kMaxAnchorSigma, true),
                                            s.number("z", 0, 0, kMaxAnchorSigma, true)};  // braces: x, y, z read in order
      }
      c.anchors.push_back(a);
    }
  }
  // "survey": what `uwbfuse survey` records about how the anchors were surveyed (its pairs,
  // residuals, bias, input file). For people and tools: accepted if it is an object, not read.
  if (top.has("survey") && !top.at("survey").is_object())
    fail(at_top("survey"), "expected an object (the record `uwbfuse survey` writes), got " + config_fields::type_name(top.at("survey")));
  if (top.has("tags")) {
    c.tags.clear();
    c.tag_settings.clear();
    const json& list = top.array("tags");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const Fields f(list[i], at_top("tags[" + std::to_string(i) + "]"),
                     {"id", "lever_arm", "anchor_bias", "anchor_plane_side", "tag_height", "imu"});
      const std::string id = f.text("id", "", true);
      check_id(id, f.field("id"));
      c.tags.push_back(id);
      TagSettings& t = c.tag_settings[id];  // a tag given twice is check_live_config's error
      if (f.has("lever_arm")) {
        const Fields l(f.at("lever_arm"), f.field("lever_arm"), {"x", "y", "z"});
        t.lever_arm = fusion::Vec3{l.number("x", 0, -kMaxLeverArm, kMaxLeverArm), l.number("y", 0, -kMaxLeverArm, kMaxLeverArm),
                                   l.number("z", 0, -kMaxLeverArm, kMaxLeverArm)};  // braces: read (and named) x, y, z in order
      }
      if (f.has("anchor_bias")) {
        const Fields b(f.at("anchor_bias"), f.field("anchor_bias"), {"sigma"});
        t.anchor_bias_sigma = b.number("sigma", fusion::TagConfig{}.init_sigma_anchor_bias, kMinAnchorBiasSigma,
                                       kMaxAnchorBiasSigma);
      }
      t.anchor_plane_side = plane_side(f, "anchor_plane_side");
      if (f.has("tag_height")) t.tag_height = f.number("tag_height", 0, -kMaxHeight, kMaxHeight);
      if (f.has("imu")) t.use_imu = f.boolean("imu", true);
    }
    if (c.tags.empty()) fail(at_top("tags"), "at least one tag is needed");
  }
  if (top.has("reference_points")) {
    c.reference_points.clear();
    const json& list = top.array("reference_points");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const Fields f(list[i], at_top("reference_points[" + std::to_string(i) + "]"), {"name", "x", "y", "z"});
      NamedPoint p;
      p.name = f.text("name", point_name(i));
      if (p.name.empty() || server::text::utf8_characters(p.name) > 64) fail(f.field("name"), "must be 1 to 64 characters");
      p.p = read_point(f, false);
      if (!f.has("z")) p.p.z() = c.anchors.empty() ? 0.0 : c.anchors.front().p.z();
      c.reference_points.push_back(p);
    }
  }
  if (top.has("sources")) {
    const json& list = top.array("sources");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string path = at_top("sources[" + std::to_string(i) + "]");
      const Fields f(list[i], path, {"name", "parser", "transport", "tag", "rate_hz", "min_latency_s", "calibration",
                                     "silent_after_s"});
      SourceConfig s;
      s.parser = f.text("parser", "", true);
      s.transport = f.text("transport", "", true);
      const SourceRole role = role_of_parser(s.parser);
      s.name = f.text("name", std::string(role == SourceRole::Imu ? "imu" : role == SourceRole::Uwb ? "uwb" : "source") +
                                  std::to_string(i));
      s.tag = f.text("tag", "T0");
      s.rate_hz = static_cast<int>(f.integer("rate_hz", 0, 1, 100));
      s.min_latency_s = f.number("min_latency_s", 0.0, 0.0, 1.0);
      s.silent_after_s = f.number("silent_after_s", s.silent_after_s, 0.0, 3600.0);
      if (f.has("calibration")) {
        const json& v = f.at("calibration");
        if (v.is_string() && !v.get<std::string>().empty()) {
          const std::filesystem::path d(v.get<std::string>());
          s.acc_calib = (d / "acc.calib").string();
          s.gyro_calib = (d / "gyro.calib").string();
        } else if (v.is_object()) {
          const Fields cf(v, f.field("calibration"), {"acc", "gyro"});
          s.acc_calib = cf.text("acc", "", true);
          s.gyro_calib = cf.text("gyro", "", true);
          if (s.acc_calib.empty() || s.gyro_calib.empty()) fail(cf.field("acc"), "file names must not be empty");
        } else {
          fail(f.field("calibration"), "expected a folder holding acc.calib and gyro.calib, or {\"acc\": FILE, \"gyro\": FILE}");
        }
        if (!is_imu_parser(s.parser)) fail(f.field("calibration"), "only IMU sources (sc-ahrs-100d2, witmotion) take a calibration");
      }
      c.sources.push_back(s);
    }
  }
  if (top.has("reconnect")) {
    const Fields f(top.at("reconnect"), at_top("reconnect"), {"initial_s", "max_s", "factor"});
    c.reconnect.initial_s = f.number("initial_s", c.reconnect.initial_s, 0.01, 3600);
    c.reconnect.max_s = f.number("max_s", std::max(c.reconnect.max_s, c.reconnect.initial_s), c.reconnect.initial_s, 3600);
    c.reconnect.factor = f.number("factor", c.reconnect.factor, 1.0, 10.0);
  }
  if (top.has("queue")) {
    const Fields f(top.at("queue"), at_top("queue"), {"capacity"});
    c.queue_capacity = static_cast<std::size_t>(f.integer("capacity", static_cast<long>(c.queue_capacity), 16, 1 << 20));
  }
  if (top.has("reorder")) {
    const Fields f(top.at("reorder"), at_top("reorder"), {"capacity", "window_s", "provisional_fixes"});
    c.reorder_capacity = static_cast<std::size_t>(f.integer("capacity", static_cast<long>(c.reorder_capacity), 16, 1 << 20));
    c.reorder_window_s = f.number("window_s", c.reorder_window_s, 0.0, 5.0);
    c.provisional_fixes = f.boolean("provisional_fixes", c.provisional_fixes);
  }
  if (top.has("noise")) {
    const json& v = top.at("noise");
    if (v.is_string() && !v.get<std::string>().empty()) {
      c.noise = {v.get<std::string>()};
    } else if (v.is_array()) {
      for (std::size_t i = 0; i < v.size(); ++i) {
        if (!v[i].is_string() || v[i].get<std::string>().empty())
          fail(at_top("noise[" + std::to_string(i) + "]"), "expected a file name (the JSON of `uwbfuse allan --out-json`)");
        c.noise.push_back(v[i].get<std::string>());
      }
    } else {
      fail(at_top("noise"), "expected a file name or a list of them (the JSON of `uwbfuse allan --out-json`)");
    }
  }
  if (top.has("listen")) c.listen = top.text("listen", "");
  if (top.has("db")) c.db = top.text("db", "");
  if (top.has("mqtt")) {
    c.mqtt = top.text("mqtt", "");
    try {
      drivers::transport::parse_mqtt_broker(*c.mqtt);
    } catch (const drivers::transport::TransportError& e) {
      fail(at_top("mqtt"), e.what());
    }
  }
  if (top.has("site")) {
    c.site = top.text("site", "");
    if (const std::string why = site_name_problem(*c.site); !why.empty()) fail(at_top("site"), why);
  }
  if (top.has("shard")) {
    std::string why;
    const auto shard = parse_shard(top.text("shard", ""), &why);
    if (!shard) fail(at_top("shard"), why);
    c.shard = *shard;
  }
  if (top.has("storage")) c.storage = parse_storage_config(top.at("storage"), at_top("storage"));  // storage_config.cpp
  if (top.has("http")) c.http = parse_http_config(top.at("http"), at_top("http"));  // http_config.cpp
  if (top.has("anchor_monitor"))
    c.anchor_monitor = parse_anchor_monitor_config(top.at("anchor_monitor"), at_top("anchor_monitor"));
  if (top.has("antenna_delays"))
    c.antenna_delays = parse_antenna_delays(top.at("antenna_delays"), at_top("antenna_delays"), "config");
  return c;
}

// The parser's own text without its "[json.exception.parse_error.101] " tag.
std::string without_tag(const std::string& what) {
  const auto close = what.find("] ");
  return what.rfind("[json.exception.", 0) == 0 && close != std::string::npos ? what.substr(close + 2) : what;
}

LiveConfig load_live_config(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ConfigError(path + ": is a folder, not a configuration file: give the JSON file itself (--config)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError("cannot read the configuration " + path + ": check the path (--config)");
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::out_of_range& e) {  // a number beyond a double's range, e.g. 1e400
    throw ConfigError(path + ": a number is out of range (" + without_tag(e.what()) +
                      "): numbers must fit a double, about 1.8e308 at most");
  } catch (const json::exception& e) {
    throw ConfigError(path + ": not valid JSON: " + without_tag(e.what()));
  } catch (const std::exception& e) {
    throw ConfigError("cannot read the configuration " + path + ": " + e.what() + " (--config)");
  }
  LiveConfig c = parse_live_config(doc, path);
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  auto resolve = [&folder](std::string& p) {
    if (!p.empty() && std::filesystem::path(p).is_relative()) p = (folder / p).string();
  };
  for (auto& s : c.sources) {
    resolve(s.acc_calib);
    resolve(s.gyro_calib);
  }
  for (auto& n : c.noise) resolve(n);
  if (c.http.tls_cert) resolve(*c.http.tls_cert);
  if (c.http.tls_key) resolve(*c.http.tls_key);
  return c;
}

nlohmann::json to_json(const LiveConfig& c) {
  json doc;
  doc["version"] = 1;
  doc["anchors"] = json::array();
  for (const auto& a : c.anchors) {
    json anchor = {{"id", a.id}, {"x", a.p.x()}, {"y", a.p.y()}, {"z", a.p.z()}};
    if (const auto it = c.anchor_sigma.find(a.id); it != c.anchor_sigma.end())
      anchor["sigma"] = {{"x", it->second.x()}, {"y", it->second.y()}, {"z", it->second.z()}};
    doc["anchors"].push_back(anchor);
  }
  doc["anchor_plane_side"] = fusion::to_string(c.anchor_plane_side);
  doc["floor_z"] = c.floor_z;
  doc["tags"] = json::array();
  for (const auto& t : c.tags) {
    json tag = {{"id", t}};
    if (const auto it = c.tag_settings.find(t); it != c.tag_settings.end()) {
      const TagSettings& s = it->second;
      if (s.lever_arm) tag["lever_arm"] = {{"x", s.lever_arm->x()}, {"y", s.lever_arm->y()}, {"z", s.lever_arm->z()}};
      if (s.anchor_bias_sigma) tag["anchor_bias"] = {{"sigma", *s.anchor_bias_sigma}};
      if (s.anchor_plane_side) tag["anchor_plane_side"] = fusion::to_string(*s.anchor_plane_side);
      if (s.tag_height) tag["tag_height"] = *s.tag_height;
      if (s.use_imu) tag["imu"] = *s.use_imu;
    }
    doc["tags"].push_back(tag);
  }
  doc["reference_points"] = json::array();
  for (const auto& p : c.reference_points)
    doc["reference_points"].push_back({{"name", p.name}, {"x", p.p.x()}, {"y", p.p.y()}, {"z", p.p.z()}});
  doc["sources"] = json::array();
  for (const auto& s : c.sources) {
    // Stored with the run and shown over REST: without an MQTT password.
    json j = {{"name", s.name}, {"parser", s.parser}, {"transport", drivers::transport::redacted_transport(s.transport)}, {"tag", s.tag},
              {"min_latency_s", s.min_latency_s}};
    if (s.rate_hz > 0) j["rate_hz"] = s.rate_hz;
    if (!s.acc_calib.empty()) j["calibration"] = {{"acc", s.acc_calib}, {"gyro", s.gyro_calib}};
    j["silent_after_s"] = s.silent_after_s;
    doc["sources"].push_back(j);
  }
  doc["reconnect"] = {{"initial_s", c.reconnect.initial_s}, {"max_s", c.reconnect.max_s}, {"factor", c.reconnect.factor}};
  doc["queue"] = {{"capacity", c.queue_capacity}};
  doc["reorder"] = {{"capacity", c.reorder_capacity}, {"window_s", c.reorder_window_s},
                    {"provisional_fixes", c.provisional_fixes}};
  if (c.listen) doc["listen"] = *c.listen;
  if (c.db) doc["db"] = *c.db;
  if (c.mqtt) doc["mqtt"] = drivers::transport::redacted_transport(*c.mqtt);
  if (c.site) doc["site"] = *c.site;
  if (c.shard.count > 1) doc["shard"] = std::to_string(c.shard.index) + "/" + std::to_string(c.shard.count);
  if (!c.noise.empty()) doc["noise"] = c.noise;
  doc["storage"] = to_json(c.storage);
  doc["http"] = to_json(c.http);
  doc["anchor_monitor"] = to_json(c.anchor_monitor);
  if (!c.antenna_delays.empty()) doc["antenna_delays"] = to_json(c.antenna_delays);
  return doc;
}

SourceConfig parse_source_option(const std::string& text, SourceRole role, int index) {
  const std::string option = std::string("--") + to_string(role);
  const auto at = text.find('@');
  if (at == std::string::npos || at == 0 || at + 1 == text.size())
    throw ConfigError(option + ": expected PARSER@TRANSPORT such as " +
                      (role == SourceRole::Imu ? "sc-ahrs-100d2@serial:/dev/ttyUSB0" : "trek1000@serial:/dev/ttyACM0") +
                      ", got '" + text + "'");
  SourceConfig s;
  s.parser = text.substr(0, at);
  s.transport = text.substr(at + 1);
  s.role = role;
  s.name = std::string(to_string(role)) + std::to_string(index);
  check_source(s, option + " " + text);
  return s;
}

}  // namespace uwbfuse::pipeline
