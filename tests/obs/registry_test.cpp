// The observability model (server/obs): declarations checked once per snapshot, Prometheus text
// grouped by family, and /health's numbers written from the same samples.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "server/obs/health_json.h"
#include "server/obs/prometheus_text.h"
#include "server/obs/registry.h"

using namespace uwbfuse;
using nlohmann::json;

namespace {

constexpr obs::Metric kThings = obs::counter("x_total", "X things.", "part/things_{source}");
constexpr obs::Metric kLevel = obs::gauge("y_meters", "Y now.", "meters", "part/level_m", obs::Json::number);
constexpr obs::Metric kUp = obs::gauge("up", "1 while up.", "", "part/up", obs::Json::boolean);
constexpr obs::Metric kPerSource = obs::counter("src_bytes_total", "Bytes.", "sources[name=source]/bytes");
constexpr obs::Metric kBias = obs::gauge("bias_meters", "Bias.", "meters", "engines[tag=tag]/biases[anchor=anchor]/b_m",
                                         obs::Json::number);

}  // namespace

TEST_CASE("value formatting and escaping", "[obs]") {
  CHECK(obs::format_value(42) == "42");
  CHECK(obs::format_value(0.25) == "0.25");
  CHECK(obs::format_value(1e-7) == "1e-07");
  CHECK(std::stod(obs::format_value(0.1 + 0.2)) == 0.1 + 0.2);  // round-trips
  CHECK(obs::format_value(std::numeric_limits<double>::infinity()) == "+Inf");
  CHECK(obs::format_value(-std::numeric_limits<double>::infinity()) == "-Inf");
  CHECK(obs::format_value(std::nan("")) == "NaN");
  CHECK(obs::escape_label_value("a\"b\\c\nd") == "a\\\"b\\\\c\\nd");
  CHECK(obs::escape_help("x\\y\nz \"q\"") == "x\\\\y\\nz \"q\"");
}

TEST_CASE("families are grouped whatever the order they come in; unknown values are left out", "[obs]") {
  obs::Samples s;
  s.add(kThings, 1, {{"source", "uwb"}});
  s.add(kLevel, 2.5);
  s.add(kThings, 3, {{"source", "say \"hi\"\\\n"}});
  s.add(kLevel, std::nan(""), {{"k", "unknown"}});
  const std::string text = obs::prometheus_text(s);
  CHECK(text ==
        "# HELP x_total X things. (/api/v1/health: part/things_{source})\n# TYPE x_total counter\nx_total{source=\"uwb\"} 1\n"
        "x_total{source=\"say \\\"hi\\\"\\\\\\n\"} 3\n# HELP y_meters Y now. (/api/v1/health: part/level_m)\n"
        "# TYPE y_meters gauge\ny_meters 2.5\n");
  // A family whose only sample is unknown is not declared at all.
  obs::Samples only_unknown;
  only_unknown.add(kLevel, std::nan(""));
  CHECK(obs::prometheus_text(only_unknown).empty());
}

TEST_CASE("histograms: cumulative buckets, +Inf = _count, _sum", "[obs]") {
  constexpr obs::Metric kLat{obs::Kind::histogram, "lat_seconds", "Latency.", "seconds"};
  obs::Samples s;
  s.add(kLat, obs::Histogram{{0.001, 0.01}, {2, 5}, 0.03, 6}, {{"part", "a"}});
  CHECK(obs::prometheus_text(s) ==
        "# HELP lat_seconds Latency.\n# TYPE lat_seconds histogram\n"
        "lat_seconds_bucket{part=\"a\",le=\"0.001\"} 2\nlat_seconds_bucket{part=\"a\",le=\"0.01\"} 5\n"
        "lat_seconds_bucket{part=\"a\",le=\"+Inf\"} 6\nlat_seconds_sum{part=\"a\"} 0.03\nlat_seconds_count{part=\"a\"} 6\n");
}

TEST_CASE("the registry refuses bad declarations and a family declared twice", "[obs]") {
  auto refused = [](const obs::Metric& m, obs::Labels labels = {}) {
    obs::Registry r;
    r.add([&m, labels](obs::Samples& s) { s.add(m, 1, labels); });
    CHECK_THROWS_AS(r.snapshot(), std::invalid_argument);
  };
  static constexpr obs::Metric kNoTotal = obs::counter("things", "");
  static constexpr obs::Metric kDigit = obs::gauge("9lives", "");
  static constexpr obs::Metric kDash = obs::gauge("a-b", "");
  static constexpr obs::Metric kUnitMissing = obs::gauge("size", "", "bytes");
  refused(kNoTotal);
  refused(kDigit);
  refused(kDash);
  refused(kUnitMissing);
  refused(kUp, {{"le", "1"}});
  refused(kUp, {{"bad-label", "1"}});
  refused(kUp, {{"__reserved", "1"}});

  // The same name from two declarations: two owners each think they own it.
  static constexpr obs::Metric kThingsAgain = obs::counter("x_total", "X things, again.");
  obs::Registry r;
  r.add([](obs::Samples& s) { s.add(kThings, 1, {{"source", "a"}}); });
  r.add([](obs::Samples& s) { s.add(kThingsAgain, 2); });
  CHECK_THROWS_WITH(r.snapshot(), Catch::Contains("x_total is declared twice"));

  // One declaration used for many series is the normal case.
  obs::Registry ok;
  ok.add([](obs::Samples& s) {
    s.add(kThings, 1, {{"source", "a"}});
    s.add(kThings, 2, {{"source", "b"}});
  });
  CHECK(ok.snapshot().all().size() == 2);
}

TEST_CASE("typed values are read at each snapshot", "[obs]") {
  obs::Registry r;
  obs::Counter c;
  obs::Gauge g;
  r.add(kThings, c, {{"source", "uwb"}});
  r.add(kLevel, g);
  c.inc();
  c.inc(4);
  g.set(-1.5);
  const obs::Samples s = r.snapshot();
  REQUIRE(s.all().size() == 2);
  CHECK(s.all()[0].value == 5);
  CHECK(s.all()[1].value == -1.5);
  c.inc();
  CHECK(r.snapshot().all()[0].value == 6);
}

TEST_CASE("/health's numbers come from the same samples, at their paths", "[obs]") {
  obs::Samples s;
  s.add(kThings, 7, {{"source", "uwb"}});
  s.add(kLevel, 0.125);
  s.add(kUp, 1);
  s.add(kPerSource, 10, {{"source", "uwb0"}});
  s.add(kPerSource, 20, {{"source", "imu0"}});
  s.add(kBias, 0.01, {{"tag", "T0"}, {"anchor", "A1"}});
  s.add(kBias, std::nan(""), {{"tag", "T0"}, {"anchor", "A2"}});
  json doc = {{"part", {{"name", "kept"}}}, {"sources", json::array({{{"name", "imu0"}, {"state", "running"}}})}};
  obs::put_health(doc, s);
  CHECK(doc["part"]["name"] == "kept");  // the owner's non-numeric fields stay
  CHECK(doc["part"]["things_uwb"] == 7);
  CHECK(doc["part"]["things_uwb"].is_number_unsigned());  // counts are whole numbers in JSON
  CHECK(doc["part"]["level_m"] == 0.125);
  CHECK(doc["part"]["up"] == true);
  REQUIRE(doc["sources"].size() == 2);
  CHECK(doc["sources"][0] == json({{"name", "imu0"}, {"state", "running"}, {"bytes", 20}}));  // found by name
  CHECK(doc["sources"][1] == json({{"name", "uwb0"}, {"bytes", 10}}));                         // appended
  CHECK(doc["engines"][0]["tag"] == "T0");
  CHECK(doc["engines"][0]["biases"][0] == json({{"anchor", "A1"}, {"b_m", 0.01}}));
  CHECK(doc["engines"][0]["biases"][1]["b_m"].is_null());  // unknown: null, as /metrics leaves it out

  // A path naming a label the sample lacks is a programming error.
  obs::Samples bad;
  bad.add(kPerSource, 1);
  json other;
  CHECK_THROWS_AS(obs::put_health(other, bad), std::invalid_argument);
}
