// The configuration file: defaults, every field read back, unknown fields and bad values named.
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "drivers/sim/paper_devices.h"
#include "server/pipeline/fusion_stage.h"
#include "server/pipeline/kit_decoder.h"
#include "server/pipeline/live_config.h"

using nlohmann::json;
using uwbfuse::pipeline::check_live_config;
using uwbfuse::pipeline::ConfigError;
using uwbfuse::pipeline::listed_tag_configs;
using uwbfuse::pipeline::parse_live_config;
using uwbfuse::pipeline::parse_source_option;
using uwbfuse::pipeline::site_tag_config;
using uwbfuse::pipeline::SourceRole;

namespace {
std::string error_of(const json& doc) {
  try {
    check_live_config(parse_live_config(doc, "c.json"), "c.json");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

json minimal() {
  return json::parse(R"({"sources":[{"parser":"trek1000","transport":"serial:/dev/ttyACM0"}]})");
}
}  // namespace

TEST_CASE("a minimal configuration gets the reference experiment's anchors and points") {
  const auto c = parse_live_config(minimal(), "c.json");
  check_live_config(c, "c.json");
  REQUIRE(c.anchors.size() == 3);
  // DESIGN.md: A0 (0,0), A1 (1.2,0), A2 (0,1.2), all at 0.3 m.
  CHECK(c.anchors[1].id == "A1");
  CHECK(c.anchors[1].p.x() == Approx(1.2));
  CHECK(c.anchors[2].p.y() == Approx(1.2));
  CHECK(c.anchors[0].p.z() == Approx(0.3));
  REQUIRE(c.reference_points.size() == 9);
  CHECK(c.reference_points[0].p.x() == Approx(0.9));  // the path starts at (0.9, 0.9)
  CHECK(c.reference_points[8].p.y() == Approx(0.3));  // and ends at (0.3, 0.3)
  CHECK(c.tags == std::vector<std::string>{"T0"});
  REQUIRE(c.sources.size() == 1);
  CHECK(c.sources[0].name == "uwb0");
  CHECK(c.queue_capacity == 16384);
  CHECK(c.reconnect.initial_s == 0.5);
  CHECK(c.reconnect.max_s == 10.0);
}

TEST_CASE("every field is read, and to_json reads back the same") {
  const json doc = json::parse(R"({
    "version": 1,
    "anchors": [{"id":"A0","x":0,"y":0,"z":2.5},{"id":"A1","x":8,"y":0,"z":2.5},{"id":"A2","x":0,"y":6,"z":2.4}],
    "anchor_plane_side": "above",
    "floor_z": -1.25,
    "tags": [{"id":"T0","anchor_bias":{"sigma":0.02},"anchor_plane_side":"below","tag_height":1.0,"imu":false},
             {"id":"T1","lever_arm":{"x":0.12,"y":-0.03,"z":0.05}}],
    "reference_points": [{"name":"door","x":1,"y":2}],
    "sources": [
      {"name":"anchor","parser":"trek1000","transport":"tcp://10.0.0.5:4001"},
      {"name":"ahrs1","parser":"sc-ahrs-100d2","transport":"serial:/dev/ttyUSB0?baud=115200","tag":"T1","rate_hz":100,
       "min_latency_s":0.002}],
    "reconnect": {"initial_s":0.25,"max_s":5,"factor":3},
    "queue": {"capacity": 1000},
    "reorder": {"capacity": 500, "window_s": 0.05, "provisional_fixes": true},
    "listen": "0.0.0.0:9000",
    "db": "/var/lib/uwbfuse/x.db",
    "storage": {"retention": {"fixes": {"days": 30, "rows": 50000000}, "measurements": {"days": 0.5}},
                "max_db_mb": 20000},
    "http": {"max_header_bytes": 8192, "read_timeout_s": 10, "rate_limit": 2.5, "allow_origin": ["https://a.example"],
             "require_read_token": true, "log_level": "warn"}})");
  const auto c = parse_live_config(doc, "c.json");
  check_live_config(c, "c.json");
  CHECK(c.anchors[2].p.z() == 2.4);
  CHECK(c.tags == std::vector<std::string>{"T0", "T1"});
  CHECK(c.reference_points[0].name == "door");
  using uwbfuse::fusion::PlaneSide;
  CHECK(c.anchor_plane_side == PlaneSide::Above);
  CHECK(c.floor_z == -1.25);
  const auto& t0 = c.tag_settings.at("T0");
  const auto& t1 = c.tag_settings.at("T1");
  CHECK(*t1.lever_arm == uwbfuse::fusion::Vec3(0.12, -0.03, 0.05));
  CHECK(!t0.lever_arm);
  CHECK(*t0.anchor_bias_sigma == 0.02);
  CHECK(!t1.anchor_bias_sigma);
  CHECK(*t0.anchor_plane_side == PlaneSide::Below);
  CHECK(*t0.tag_height == 1.0);
  CHECK(*t0.use_imu == false);
  CHECK(!t1.anchor_plane_side);  // not given: the site's
  CHECK(!t1.tag_height);
  CHECK(!t1.use_imu);
  CHECK(c.reference_points[0].p.z() == 2.5);  // no z: the first anchor's height
  CHECK(c.sources[1].tag == "T1");
  CHECK(c.sources[1].rate_hz == 100);
  CHECK(c.sources[1].min_latency_s == 0.002);
  CHECK(c.reconnect.factor == 3);
  CHECK(c.queue_capacity == 1000);
  CHECK(c.reorder_window_s == 0.05);
  CHECK(c.provisional_fixes);
  CHECK_FALSE(uwbfuse::pipeline::default_live_config().provisional_fixes);
  CHECK(*c.listen == "0.0.0.0:9000");
  CHECK(c.storage.retention.fixes.max_age_days == 30);
  CHECK(c.storage.retention.fixes.max_rows == 50'000'000);
  CHECK(c.storage.retention.measurements.max_age_days == 0.5);
  CHECK(c.storage.retention.measurements.max_rows == 0);  // not given: no limit
  CHECK(c.storage.max_db_bytes() == 20000ULL * 1024 * 1024);
  namespace hs = uwbfuse::pipeline::http_settings;
  CHECK(c.http.uint(hs::kMaxHeaderBytes) == 8192u);
  CHECK(c.http.uint(hs::kReadTimeout) == 10u);
  CHECK(!c.http.uint(hs::kMaxBodyBytes));  // not given: the flag's default applies
  CHECK(c.http.rate_limit == 2.5);
  CHECK(c.http.allow_origin == std::vector<std::string>{"https://a.example"});
  CHECK(c.http.require_read_token == true);
  CHECK(c.http.log_level == "warn");
  const json written = uwbfuse::pipeline::to_json(c);
  CHECK(written["anchor_plane_side"] == "above");
  CHECK(written["floor_z"] == -1.25);
  CHECK(written["tags"][0] == json::parse(R"({"id":"T0","anchor_bias":{"sigma":0.02},"anchor_plane_side":"below",
                                              "tag_height":1.0,"imu":false})"));
  CHECK(written["tags"][1] == json::parse(R"({"id":"T1","lever_arm":{"x":0.12,"y":-0.03,"z":0.05}})"));
  const auto again = parse_live_config(written, "again");
  CHECK(again.anchor_plane_side == c.anchor_plane_side);
  CHECK(again.floor_z == c.floor_z);
  CHECK(again.tag_settings == c.tag_settings);
  CHECK(uwbfuse::pipeline::to_json(again) == written);
}

TEST_CASE("anchors[].sigma is read, checked and written back; a survey object is accepted and not kept") {
  json doc = minimal();
  doc["anchors"] = json::parse(R"([{"id":"A0","x":0,"y":0,"z":2.5,"sigma":{"x":0,"y":0,"z":0}},
                                   {"id":"A1","x":8,"y":0,"z":2.5,"sigma":{"x":0.004,"y":0,"z":0.02}},
                                   {"id":"A2","x":0,"y":6,"z":2.4}])");
  doc["survey"] = json::parse(R"({"bias_m":0.031,"pairs":[{"from":"A0","to":"A1","count":12}],"anything":[1,2]})");
  const auto c = parse_live_config(doc, "c.json");
  check_live_config(c, "c.json");
  REQUIRE(c.anchor_sigma.size() == 2);
  CHECK(c.anchor_sigma.at("A1") == uwbfuse::fusion::Vec3(0.004, 0, 0.02));
  CHECK(c.anchor_sigma.at("A0") == uwbfuse::fusion::Vec3::Zero());
  CHECK(c.anchor_sigma.count("A2") == 0);  // no sigma given: none stored
  const json written = uwbfuse::pipeline::to_json(c);
  CHECK(written["anchors"][1]["sigma"] == json::parse(R"({"x":0.004,"y":0.0,"z":0.02})"));
  CHECK(!written["anchors"][2].contains("sigma"));
  CHECK(!written.contains("survey"));  // ignored: not part of the effective configuration
  CHECK(parse_live_config(written, "again").anchor_sigma == c.anchor_sigma);

  json d = doc;
  d["anchors"][1]["sigma"]["y"] = -0.1;
  CHECK(error_of(d).find("c.json: anchors[1].sigma.y: must be from 0 to 100, got -0.1") != std::string::npos);
  d = doc;
  d["anchors"][1]["sigma"].erase("z");
  CHECK(error_of(d).find("anchors[1].sigma.z: required (a number from 0 to 100)") != std::string::npos);
  d = doc;
  d["anchors"][1]["sigma"]["w"] = 1;
  CHECK(error_of(d).find("anchors[1].sigma.w: unknown field (accepted here: x, y, z)") != std::string::npos);
  d = doc;
  d["anchors"][1]["sigma"] = 0.01;
  CHECK(error_of(d).find("anchors[1].sigma: expected an object, got number") != std::string::npos);
  d = doc;
  d["survey"] = "yesterday";
  CHECK(error_of(d).find("c.json: survey: expected an object (the record `uwbfuse survey` writes), got string") !=
        std::string::npos);
}

TEST_CASE("the site's mirror policy and a tag's settings make that tag's estimator configuration") {
  using uwbfuse::fusion::PlaneSide;
  json doc = minimal();
  doc["anchor_plane_side"] = "below";
  doc["floor_z"] = 0.5;
  doc["tags"] = json::parse(R"([{"id":"T0"},{"id":"T1","anchor_plane_side":"above","tag_height":1.0,"imu":false,
                                 "lever_arm":{"x":0.1},"anchor_bias":{}}])");
  const auto c = parse_live_config(doc, "c.json");
  uwbfuse::fusion::TagConfig base;
  base.range_sigma = 0.2;  // what the caller gives (the noise files') is kept
  const auto site = uwbfuse::pipeline::site_tag_config(c, base);
  CHECK(site.anchor_plane_side == PlaneSide::Below);
  CHECK(site.floor_z == 0.5);
  CHECK(site.range_sigma == 0.2);
  const auto listed = uwbfuse::pipeline::listed_tag_configs(c, site);
  REQUIRE(listed.size() == 2);
  const auto& t0 = listed.at("T0");  // listed without settings: the site's
  CHECK(t0.anchor_plane_side == PlaneSide::Below);
  CHECK(std::isnan(t0.tag_height));
  CHECK(t0.use_imu);
  const auto& t1 = listed.at("T1");
  CHECK(t1.anchor_plane_side == PlaneSide::Above);
  CHECK(t1.floor_z == 0.5);
  CHECK(t1.tag_height == 1.0);
  CHECK(!t1.use_imu);
  CHECK(t1.imu.lever_arm == uwbfuse::fusion::Vec3(0.1, 0, 0));
  CHECK(t1.estimate_anchor_biases);
  CHECK(t1.init_sigma_anchor_bias == uwbfuse::fusion::TagConfig{}.init_sigma_anchor_bias);
  CHECK(t1.range_sigma == 0.2);

  // Nothing given: the estimator's own defaults.
  const auto plain = parse_live_config(minimal(), "c.json");
  CHECK(plain.anchor_plane_side == PlaneSide::Floor);
  CHECK(plain.floor_z == 0.0);
  CHECK(uwbfuse::pipeline::site_tag_config(plain, {}).anchor_plane_side == uwbfuse::fusion::TagConfig{}.anchor_plane_side);
}

TEST_CASE("unknown fields and bad values are errors that name the field") {
  json d = minimal();
  d["anchor"] = json::array();
  CHECK(error_of(d).find("c.json:.anchor: unknown field") != std::string::npos);
  d = minimal();
  d["sources"][0]["baud"] = 9600;
  CHECK(error_of(d).find("sources[0].baud: unknown field") != std::string::npos);
  d = minimal();
  d["sources"][0]["parser"] = "trek2000";
  CHECK(error_of(d).find("sources[0].parser: unknown parser \"trek2000\" (accepted: trek1000,") != std::string::npos);
  d = minimal();
  d["sources"][0]["transport"] = "serial:/dev/ttyACM0?baud=x";
  CHECK(error_of(d).find("sources[0].transport: transport 'serial:/dev/ttyACM0?baud=x': baud must be") != std::string::npos);
  d = minimal();
  d["anchors"] = json::parse(R"([{"id":"A0","x":"0","y":0,"z":0}])");
  CHECK(error_of(d).find("anchors[0].x: expected a number, got string") != std::string::npos);
  d = minimal();
  d["queue"] = {{"capacity", 2}};
  CHECK(error_of(d).find("queue.capacity: must be from 16 to") != std::string::npos);
  d = minimal();
  d["sources"].push_back({{"parser", "sc-ahrs-100d2"}, {"transport", "stdin"}, {"tag", "T9"}});
  CHECK(error_of(d).find("sources[1].tag: \"T9\" is not one of the tags (T0)") != std::string::npos);
  d = minimal();
  d["sources"] = json::array();
  CHECK(error_of(d).empty());  // a site without devices yet (a survey's output) is valid; serve says so
  d = minimal();
  d["sources"][0]["rate_hz"] = 50;
  CHECK(error_of(d).find("rate_hz: only the sc-ahrs-100d2 parser") != std::string::npos);
  d = minimal();
  d["storage"] = json::parse(R"({"retention":{"fixes":{"weeks":2}}})");
  CHECK(error_of(d).find("storage.retention.fixes.weeks: unknown field (accepted here: days, rows)") != std::string::npos);
  d = minimal();
  d["storage"] = json::parse(R"({"retention":{"fixes":{"days":-1}}})");
  CHECK(error_of(d).find("storage.retention.fixes.days: must be from 0 to 36500, got -1") != std::string::npos);
  d = minimal();
  d["storage"] = json::parse(R"({"retention":{"measurements":{"rows":1.5}}})");
  CHECK(error_of(d).find("storage.retention.measurements.rows: expected a whole number, got 1.5") != std::string::npos);
  d = minimal();
  d["tags"] = json::parse(R"([{"id":"T0","lever_arm":{"x":20}}])");
  CHECK(error_of(d).find("tags[0].lever_arm.x: must be from -10") != std::string::npos);
  d = minimal();
  d["tags"] = json::parse(R"([{"id":"T0","lever_arm":[0.1,0,0]}])");
  CHECK(error_of(d).find("tags[0].lever_arm: expected an object, got array") != std::string::npos);
  d = minimal();
  d["tags"] = json::parse(R"([{"id":"T0","anchor_bias":{"sigma":0}}])");
  CHECK(error_of(d).find("tags[0].anchor_bias.sigma: must be from 0.0001 to 1") != std::string::npos);
  d = minimal();
  d["tags"] = json::parse(R"([{"id":"T0","anchor_bias":true}])");
  CHECK(error_of(d).find("tags[0].anchor_bias: expected an object, got boolean") != std::string::npos);
  d = minimal();
  d["anchor_plane_side"] = "ceiling";
  CHECK(error_of(d).find("c.json:.anchor_plane_side: one of floor, below, above; got \"ceiling\"") != std::string::npos);
  d = minimal();
  d["anchor_plane_side"] = 1;
  CHECK(error_of(d).find("anchor_plane_side: expected a string, got number") != std::string::npos);
  d = minimal();
  d["floor_z"] = "0";
  CHECK(error_of(d).find("c.json:.floor_z: expected a number, got string") != std::string::npos);
  d = minimal();
  d["floor_z"] = 2000;
  CHECK(error_of(d).find("c.json:.floor_z: must be from -1000 to 1000, got 2000") != std::string::npos);
  d = minimal();
  d["tags"] = json::parse(R"([{"id":"T0","anchor_plane_side":"Floor"}])");
  CHECK(error_of(d).find("tags[0].anchor_plane_side: one of floor, below, above; got \"Floor\"") != std::string::npos);
  d = minimal();
  d["tags"] = json::parse(R"([{"id":"T0","tag_height":"1.2"}])");
  CHECK(error_of(d).find("tags[0].tag_height: expected a number, got string") != std::string::npos);
  d = minimal();
  d["tags"] = json::parse(R"([{"id":"T0","tag_height":1200}])");  // mm given as m
  CHECK(error_of(d).find("tags[0].tag_height: must be from -1000 to 1000, got 1200") != std::string::npos);
  d = minimal();
  d["tags"] = json::parse(R"([{"id":"T0","imu":"off"}])");
  CHECK(error_of(d).find("tags[0].imu: expected true or false, got \"off\"") != std::string::npos);
  d = minimal();
  d["reorder"] = json::parse(R"({"provisional_fixes":"yes"})");
  CHECK(error_of(d).find("reorder.provisional_fixes: expected true or false, got \"yes\"") != std::string::npos);
  d = minimal();
  d["tags"] = json::parse(R"([{"id":"T0","use_imu":false}])");  // the TagConfig name, not the file's
  CHECK(error_of(d).find("tags[0].use_imu: unknown field (accepted here: anchor_bias, anchor_plane_side, id, imu, "
                         "lever_arm, tag_height)") != std::string::npos);
  d = minimal();
  d["storage"] = json::parse(R"({"max_db_mb":"big"})");
  CHECK(error_of(d).find("storage.max_db_mb: expected a number, got string") != std::string::npos);
}

namespace {

// The simulated kit's measurements (anchor positions first) up to simulated time `seconds`.
std::vector<uwbfuse::drivers::Measurement> kit_measurements(uwbfuse::drivers::sim::PaperDevices& devices, double seconds) {
  std::vector<uwbfuse::drivers::Measurement> measurements;
  for (const auto& anchor : devices.anchor_positions()) measurements.emplace_back(anchor);
  uwbfuse::pipeline::KitDecoder decoder(devices);
  uwbfuse::drivers::sim::DeviceEvent ev;
  const uwbfuse::drivers::MeasurementSink keep = [&](const uwbfuse::drivers::Measurement& m) { measurements.push_back(m); };
  while (devices.next(ev) && ev.t < seconds) decoder.feed(ev, keep);
  return measurements;
}

// The same measurements through three stages: how far (m) the first stage's fixes are from the
// second's and from the third's, fix by fix (the largest gap), and whether the first two made
// as many fixes.
struct StageGaps {
  std::size_t fixes = 0;
  bool same_count = false;
  double to_second = 0.0, to_third = 0.0;
};
StageGaps stage_gaps(uwbfuse::pipeline::FusionStage& first, uwbfuse::pipeline::FusionStage& second,
                     uwbfuse::pipeline::FusionStage& third, const std::vector<uwbfuse::drivers::Measurement>& ms) {
  std::vector<uwbfuse::fusion::Fix> a, b, n;
  for (const auto& m : ms) {
    first.feed(m, [&](const std::string&, const uwbfuse::fusion::Fix& f) { a.push_back(f); });
    second.feed(m, [&](const std::string&, const uwbfuse::fusion::Fix& f) { b.push_back(f); });
    third.feed(m, [&](const std::string&, const uwbfuse::fusion::Fix& f) { n.push_back(f); });
  }
  StageGaps g;
  g.fixes = a.size();
  g.same_count = a.size() == b.size();
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) g.to_second = std::max(g.to_second, (a[i].p - b[i].p).norm());
  for (std::size_t i = 0; i < std::min(a.size(), n.size()); ++i) g.to_third = std::max(g.to_third, (a[i].p - n[i].p).norm());
  return g;
}
}  // namespace

TEST_CASE("a tag's lever arm from the configuration reaches that tag's engine") {
  // The simulated kit with its antenna 16 cm off the IMU, through three stages: one told the
  // lever arm per tag (as `serve` does from "tags[i].lever_arm"), one with it in the engine
  // configuration (as `replay --lever-arm` does), one without. The first two give the same
  // fixes; the third differs once the vehicle turns.
  json doc = minimal();
  doc["tags"] = json::parse(R"([{"id":"T0","lever_arm":{"x":0.15,"y":0.05,"z":0}}])");
  const auto config = parse_live_config(doc, "c.json");
  uwbfuse::drivers::sim::PaperDevicesConfig kit;
  kit.scenario.lever_arm = *config.tag_settings.at("T0").lever_arm;
  uwbfuse::drivers::sim::PaperDevices devices(kit);
  uwbfuse::fusion::TagConfig with_lever;
  with_lever.imu.lever_arm = kit.scenario.lever_arm;
  uwbfuse::pipeline::FusionStage per_tag, global(with_lever), none;
  for (const auto& [tag, c] : listed_tag_configs(config, site_tag_config(config, {}))) per_tag.set_tag_config(tag, c);
  const auto measurements = kit_measurements(devices, 40.0);  // the first stop and turn
  const StageGaps g = stage_gaps(per_tag, global, none, measurements);
  REQUIRE(g.fixes > 300);
  REQUIRE(g.same_count);
  CHECK(g.to_second == 0.0);
  CHECK(g.to_third > 0.01);  // m
}

TEST_CASE("a tag's per-anchor range biases from the configuration reach that tag's engine") {
  // As for the lever arm: the stage told per tag ("tags[i].anchor_bias") and one with the biases
  // in its engine configuration (`replay --anchor-bias on --anchor-bias-sigma`) give the same
  // fixes; a stage without them differs.
  json doc = minimal();
  doc["tags"] = json::parse(R"([{"id":"T0","anchor_bias":{"sigma":0.03}}])");
  const auto config = parse_live_config(doc, "c.json");
  uwbfuse::drivers::sim::PaperDevices devices{uwbfuse::drivers::sim::PaperDevicesConfig{}};
  const auto measurements = kit_measurements(devices, 40.0);
  uwbfuse::fusion::TagConfig with_bias;
  with_bias.estimate_anchor_biases = true;
  with_bias.init_sigma_anchor_bias = 0.03;
  uwbfuse::pipeline::FusionStage per_tag, global(with_bias), none;
  for (const auto& [tag, c] : listed_tag_configs(config, site_tag_config(config, {}))) per_tag.set_tag_config(tag, c);
  const StageGaps g = stage_gaps(per_tag, global, none, measurements);
  REQUIRE(g.fixes > 300);
  REQUIRE(g.same_count);
  CHECK(g.to_second == 0.0);
  CHECK(g.to_third > 1e-4);  // m
}

TEST_CASE("each tag's engine is made with that tag's configuration") {
  // One stage, two tags on the same simulated measurements (T1 is a copy of T0 under another
  // id): T0 is configured at a known height of 1.0 m, T1 not, so T0's UWB-only fixes are solved
  // at 1.0 m and T1's are not (the kit's tag rides at the anchors' 0.3 m), from the same ranges.
  json doc = minimal();
  doc["anchor_plane_side"] = "below";
  doc["tags"] = json::parse(R"([{"id":"T0","tag_height":1.0},{"id":"T1"}])");
  const auto config = parse_live_config(doc, "c.json");
  const auto site = site_tag_config(config, {});
  uwbfuse::pipeline::FusionStage stage(site);
  for (const auto& [tag, c] : listed_tag_configs(config, site)) stage.set_tag_config(tag, c);
  CHECK(stage.config_for("T0").tag_height == 1.0);
  CHECK(std::isnan(stage.config_for("T1").tag_height));
  CHECK(stage.config_for("T1").anchor_plane_side == uwbfuse::fusion::PlaneSide::Below);
  CHECK(&stage.config_for("T9") == &stage.default_config());  // a tag nobody configured
  CHECK(stage.default_config().anchor_plane_side == uwbfuse::fusion::PlaneSide::Below);

  uwbfuse::drivers::sim::PaperDevices devices{uwbfuse::drivers::sim::PaperDevicesConfig{}};
  const auto measurements = kit_measurements(devices, 20.0);
  std::map<std::string, std::vector<double>> uwb_z;  // by tag, m
  const auto feed = [&](const uwbfuse::drivers::Measurement& m) {
    stage.feed(m, [&](const std::string& tag, const uwbfuse::fusion::Fix& f) {
      if (f.source == uwbfuse::fusion::FixSource::Uwb) uwb_z[tag].push_back(f.p.z());
    });
  };
  const auto as_t1 = [](uwbfuse::drivers::Measurement m) {
    if (auto* r = std::get_if<uwbfuse::drivers::RangeReport>(&m)) r->tag = "T1";
    if (auto* i = std::get_if<uwbfuse::drivers::ImuReport>(&m)) i->tag = "T1";
    return m;
  };
  const std::size_t half = measurements.size() / 2;
  for (std::size_t i = 0; i < half; ++i) {
    feed(measurements[i]);
    feed(as_t1(measurements[i]));
  }
  REQUIRE(uwb_z["T0"].size() > 20);
  REQUIRE(uwb_z["T1"].size() == uwb_z["T0"].size());
  for (const double z : uwb_z["T0"]) CHECK(z == Approx(1.0).margin(1e-9));
  for (const double z : uwb_z["T1"]) CHECK(std::abs(z - 1.0) > 0.3);  // m

  // A new configuration for a running tag: its engine restarts with it.
  auto t1 = stage.config_for("T1");
  t1.tag_height = 0.8;
  stage.set_tag_config("T1", t1);
  uwb_z.clear();
  for (std::size_t i = half; i < measurements.size(); ++i) {
    feed(measurements[i]);
    feed(as_t1(measurements[i]));
  }
  REQUIRE(uwb_z["T1"].size() > 20);
  for (const double z : uwb_z["T0"]) CHECK(z == Approx(1.0).margin(1e-9));
  for (const double z : uwb_z["T1"]) CHECK(z == Approx(0.8).margin(1e-9));
}

TEST_CASE("--uwb / --imu take PARSER@TRANSPORT and check the role") {
  const auto s = parse_source_option("trek1000@serial:/dev/ttyACM0", SourceRole::Uwb, 0);
  CHECK(s.name == "uwb0");
  CHECK(s.parser == "trek1000");
  CHECK(s.transport == "serial:/dev/ttyACM0");
  const auto i = parse_source_option("sc-ahrs-100d2@tcp://127.0.0.1:9001", SourceRole::Imu, 1);
  CHECK(i.name == "imu1");
  CHECK_THROWS_WITH(parse_source_option("sc-ahrs-100d2@stdin", SourceRole::Uwb, 0),
                    Catch::Contains("is an IMU parser; give it with --imu"));
  CHECK_THROWS_WITH(parse_source_option("trek1000", SourceRole::Uwb, 0), Catch::Contains("expected PARSER@TRANSPORT"));
}

TEST_CASE("anchor_monitor: read, written back, unknown fields and bad values named") {
  json d = minimal();
  d["anchor_monitor"] = json::parse(R"({"sigma_m": 0.03, "hold_s": 90, "window_s": 30, "clear_s": 5, "sigma_floor_m": 0.01})");
  const auto c = parse_live_config(d, "c.json");
  CHECK(c.anchor_monitor.sigma_m == 0.03);
  CHECK(c.anchor_monitor.hold_s == 90);
  CHECK(c.anchor_monitor.window_s == 30);
  CHECK(c.anchor_monitor.clear_s == 5);
  CHECK(c.anchor_monitor.sigma_floor_m == 0.01);
  const auto again = parse_live_config(uwbfuse::pipeline::to_json(c), "again.json");
  CHECK(again.anchor_monitor.hold_s == 90);
  CHECK(again.anchor_monitor.sigma_m == 0.03);
  CHECK(parse_live_config(minimal(), "c.json").anchor_monitor.hold_s == 60);  // the default

  d["anchor_monitor"] = json::parse(R"({"sigma": 0.03})");
  CHECK(error_of(d).find("c.json: anchor_monitor.sigma: unknown field (accepted here: clear_s, hold_s, sigma_floor_m, "
                         "sigma_m, window_s)") != std::string::npos);
  d["anchor_monitor"] = json::parse(R"({"hold_s": 0})");
  CHECK(error_of(d).find("anchor_monitor.hold_s: must be from 1 to 86400, got 0") != std::string::npos);
  d["anchor_monitor"] = json::parse(R"({"sigma_m": "5 cm"})");
  CHECK(error_of(d).find("anchor_monitor.sigma_m: expected a number, got string") != std::string::npos);
}

TEST_CASE("the fusion stage feeds anchor ranges to a monitor made again for every anchor set") {
  uwbfuse::pipeline::FusionStage stage;
  uwbfuse::fusion::survey::MovedAnchorConfig cfg;
  cfg.hold_s = 30;
  stage.set_anchor_monitor(cfg);
  stage.set_anchors({{"A0", {0, 0, 2}}, {"A1", {5, 0, 2}}, {"A2", {0, 4, 2}}, {"A3", {5, 4, 2}}});
  auto ignore = [](const std::string&, const uwbfuse::fusion::Fix&) {};
  for (int k = 0; k < 40; ++k) {
    stage.feed(uwbfuse::drivers::InterAnchorRange{k * 1.0, "A0", "A1", 5.03}, ignore);
    stage.feed(uwbfuse::drivers::InterAnchorRange{k * 1.0 + 0.5, "A0", "A9", 5.0}, ignore);
  }
  CHECK(stage.anchor_monitor().config().hold_s == 30);
  CHECK(stage.anchor_monitor().status().state == uwbfuse::fusion::survey::MonitorState::Ok);
  CHECK(stage.anchor_range_counters().received == 80);
  CHECK(stage.anchor_range_counters().used == 40);
  CHECK(stage.anchor_range_counters().unknown_anchor == 40);
  const auto before = stage.anchor_monitor_revision();
  // An anchor announced again where it was changes nothing; one that moved is a new geometry.
  stage.feed(uwbfuse::drivers::AnchorPosition{"A1", {5, 0, 2}}, ignore);
  CHECK(stage.anchor_monitor_revision() == before);
  stage.feed(uwbfuse::drivers::AnchorPosition{"A1", {5.3, 0, 2}}, ignore);
  CHECK(stage.anchor_monitor_revision() != before);
  CHECK(stage.anchor_monitor().anchors()[1].p.x() == 5.3);
  CHECK(stage.anchor_monitor().config().hold_s == 30);
  CHECK(stage.anchor_monitor().status().state == uwbfuse::fusion::survey::MonitorState::NoData);
  CHECK(stage.anchor_range_counters().received == 80);  // the run's counters go on
}
