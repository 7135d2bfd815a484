// The configuration file: defaults, every field read back, unknown fields and bad values named.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "drivers/sim/paper_devices.h"
#include "server/pipeline/fusion_stage.h"
#include "server/pipeline/kit_decoder.h"
#include "server/pipeline/live_config.h"

using nlohmann::json;
using uwbfuse::pipeline::check_live_config;
using uwbfuse::pipeline::ConfigError;
using uwbfuse::pipeline::parse_live_config;
using uwbfuse::pipeline::parse_source_option;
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
  CHECK(c.queue_capacity == 4096);
  CHECK(c.reconnect.initial_s == 0.5);
  CHECK(c.reconnect.max_s == 10.0);
}

TEST_CASE("every field is read, and to_json reads back the same") {
  const json doc = json::parse(R"({
    "version": 1,
    "anchors": [{"id":"A0","x":0,"y":0,"z":2.5},{"id":"A1","x":8,"y":0,"z":2.5},{"id":"A2","x":0,"y":6,"z":2.4}],
    "tags": [{"id":"T0","anchor_bias":{"sigma":0.02}},{"id":"T1","lever_arm":{"x":0.12,"y":-0.03,"z":0.05}}],
    "reference_points": [{"name":"door","x":1,"y":2}],
    "sources": [
      {"name":"anchor","parser":"trek1000","transport":"tcp://10.0.0.5:4001"},
      {"name":"ahrs1","parser":"sc-ahrs-100d2","transport":"serial:/dev/ttyUSB0?baud=115200","tag":"T1","rate_hz":100,
       "min_latency_s":0.002}],
    "reconnect": {"initial_s":0.25,"max_s":5,"factor":3},
    "queue": {"capacity": 1000},
    "reorder": {"capacity": 500, "window_s": 0.05},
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
  CHECK(c.lever_arms.at("T1") == uwbfuse::fusion::Vec3(0.12, -0.03, 0.05));
  CHECK(c.lever_arms.count("T0") == 0);
  CHECK(c.anchor_bias_sigmas.at("T0") == 0.02);
  CHECK(c.anchor_bias_sigmas.count("T1") == 0);
  CHECK(c.reference_points[0].p.z() == 2.5);  // no z: the first anchor's height
  CHECK(c.sources[1].tag == "T1");
  CHECK(c.sources[1].rate_hz == 100);
  CHECK(c.sources[1].min_latency_s == 0.002);
  CHECK(c.reconnect.factor == 3);
  CHECK(c.queue_capacity == 1000);
  CHECK(c.reorder_window_s == 0.05);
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
  const auto again = parse_live_config(uwbfuse::pipeline::to_json(c), "again");
  CHECK(uwbfuse::pipeline::to_json(again) == uwbfuse::pipeline::to_json(c));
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
  CHECK(error_of(d).find("sources: at least one source") != std::string::npos);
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
  kit.scenario.lever_arm = config.lever_arms.at("T0");
  uwbfuse::drivers::sim::PaperDevices devices(kit);
  uwbfuse::fusion::TagConfig with_lever;
  with_lever.ekf.lever_arm = kit.scenario.lever_arm;
  uwbfuse::pipeline::FusionStage per_tag, global(with_lever), none;
  for (const auto& [tag, l] : config.lever_arms) per_tag.set_lever_arm(tag, l);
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
  with_bias.ekf.init_sigma_anchor_bias = 0.03;
  uwbfuse::pipeline::FusionStage per_tag, global(with_bias), none;
  for (const auto& [tag, sigma] : config.anchor_bias_sigmas) per_tag.set_anchor_bias(tag, sigma);
  const StageGaps g = stage_gaps(per_tag, global, none, measurements);
  REQUIRE(g.fixes > 300);
  REQUIRE(g.same_count);
  CHECK(g.to_second == 0.0);
  CHECK(g.to_third > 1e-4);  // m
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
