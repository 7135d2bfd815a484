// /metrics in the Prometheus text format 0.0.4, checked line by line: HELP then TYPE once per
// family, samples of a family together, label quoting, cumulative buckets ending in +Inf = _count,
// _sum; the store's numbers equal its counters and /health's; registered families are included.
// (The renderer itself: tests/obs/registry_test.cpp.)
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <regex>
#include <sstream>
#include <tuple>

#include "api_test_util.h"
#include "server/obs/prometheus_text.h"

using namespace uwbfuse;
using namespace uwbfuse::server;
using test::ApiFixture;

namespace {

struct Parsed {
  std::map<std::string, std::string> type, help;
  std::vector<std::tuple<std::string, std::string, std::string>> samples;  // name, labels text, value
};

// A strict reader of the exposition format: fails the test on any line it does not accept.
Parsed parse_exposition(const std::string& text) {
  Parsed p;
  REQUIRE(!text.empty());
  REQUIRE(text.back() == '\n');
  static const std::regex help_re(R"(# HELP ([a-zA-Z_:][a-zA-Z0-9_:]*) (.*))");
  static const std::regex type_re(R"(# TYPE ([a-zA-Z_:][a-zA-Z0-9_:]*) (counter|gauge|histogram|summary|untyped))");
  static const std::regex sample_re(
      R"(([a-zA-Z_:][a-zA-Z0-9_:]*)(\{(?:[a-zA-Z_][a-zA-Z0-9_]*="(?:[^"\\\n]|\\[\\"n])*",?)*\})? ([^ ]+))");
  std::istringstream in(text);
  std::string line, current;
  std::set<std::string> finished;
  while (std::getline(in, line)) {
    INFO(line);
    std::smatch m;
    if (std::regex_match(line, m, help_re)) {
      const std::string name = m[1];
      REQUIRE(p.help.count(name) == 0);   // one HELP per family
      REQUIRE(finished.count(name) == 0);
      if (!current.empty()) finished.insert(current);
      current = name;
      p.help[name] = m[2];
    } else if (std::regex_match(line, m, type_re)) {
      REQUIRE(m[1] == current);           // TYPE right after its HELP, before any sample
      REQUIRE(p.type.count(current) == 0);
      p.type[current] = m[2];
    } else {
      REQUIRE(std::regex_match(line, m, sample_re));
      std::string name = m[1];
      std::string family = name;
      if (p.type[current] == "histogram")
        for (const char* suffix : {"_bucket", "_sum", "_count"})
          if (name.size() > std::strlen(suffix) && name.ends_with(suffix) && name.substr(0, name.size() - std::strlen(suffix)) == current)
            family = current;
      REQUIRE(family == current);         // samples belong to the family just declared
      REQUIRE(p.type.count(current) == 1);
      const std::string value = m[3];
      if (value != "+Inf" && value != "-Inf" && value != "NaN") {
        std::size_t used = 0;
        (void)std::stod(value, &used);
        REQUIRE(used == value.size());
      }
      p.samples.emplace_back(name, m[2].matched ? std::string(m[2]) : "", value);
    }
  }
  return p;
}

double sample(const Parsed& p, const std::string& name, const std::string& labels = "") {
  for (const auto& [n, l, v] : p.samples)
    if (n == name && l == labels) return std::stod(v);
  FAIL("no sample " << name << labels);
  return 0;
}

}  // namespace

TEST_CASE("the histogram counts each value in its bucket, cumulatively", "[api.metrics]") {
  store::LatencyHistogram h;
  std::vector<double> values;
  for (int i = 0; i < 500; ++i) values.push_back(0.0001 * std::pow(1.03, i));  // 0.1 ms .. ~0.26e3 s
  values.push_back(0.001);  // exactly on a bound: counts in it (le)
  for (double v : values) h.observe(v);
  const auto s = h.snapshot();
  REQUIRE(s.upper_bounds.size() == s.cumulative.size());
  double sum = 0;
  for (double v : values) sum += v;
  CHECK(s.count == values.size());
  CHECK(s.sum == Approx(sum).epsilon(1e-12));
  for (std::size_t i = 0; i < s.upper_bounds.size(); ++i) {
    const auto brute = std::count_if(values.begin(), values.end(), [&](double v) { return v <= s.upper_bounds[i]; });
    CHECK(s.cumulative[i] == static_cast<std::uint64_t>(brute));
  }
  static constexpr obs::Metric kLat{obs::Kind::histogram, "lat_seconds", "Latency.", "seconds"};
  obs::Samples m;
  m.add(kLat, obs::Histogram{s.upper_bounds, s.cumulative, s.sum, s.count}, {{"part", "a"}});
  const auto p = parse_exposition(obs::prometheus_text(m));
  CHECK(p.type.at("lat_seconds") == "histogram");
  double prev = 0;
  int buckets = 0;
  std::string last_le;
  for (const auto& [name, labels, value] : p.samples) {
    if (name != "lat_seconds_bucket") continue;
    ++buckets;
    CHECK_THAT(labels, Catch::StartsWith("{part=\"a\",le=\""));
    CHECK(std::stod(value) >= prev);
    prev = std::stod(value);
    last_le = labels;
  }
  CHECK(buckets == static_cast<int>(s.upper_bounds.size()) + 1);
  CHECK(last_le == "{part=\"a\",le=\"+Inf\"}");
  CHECK(prev == static_cast<double>(values.size()));
  CHECK(sample(p, "lat_seconds_count", "{part=\"a\"}") == static_cast<double>(values.size()));
  CHECK(sample(p, "lat_seconds_sum", "{part=\"a\"}") == Approx(sum).epsilon(1e-12));
  CHECK(sample(p, "lat_seconds_bucket", "{part=\"a\",le=\"0.001\"}") ==
        static_cast<double>(std::count_if(values.begin(), values.end(), [](double v) { return v <= 0.001; })));
}

TEST_CASE("GET /metrics: the store's counters, the API's, and the providers'", "[api.metrics]") {
  ApiFixture fx;
  static constexpr obs::Metric kDropped = obs::counter("uwbfuse_ws_dropped_total", "Messages dropped for slow clients.");
  static constexpr obs::Metric kClients = obs::gauge("uwbfuse_ws_clients", "Connected WebSocket clients.");
  fx.api.registry().add([](obs::Samples& m) {
    m.add(kDropped, 7);
    m.add(kClients, 3);
  });
  fx.get("/api/v1/nope");  // one 4xx
  const auto r = fx.get("/metrics");
  REQUIRE(r.status == 200);
  CHECK(r.content_type == "text/plain; version=0.0.4; charset=utf-8");
  const auto p = parse_exposition(r.body);
  const auto c = fx.store.counters();
  CHECK(sample(p, "uwbfuse_store_fixes_written_total") == static_cast<double>(c.written_fixes));
  CHECK(c.written_fixes == 250);
  CHECK(sample(p, "uwbfuse_store_measurements_written_total") == 0);
  CHECK(sample(p, "uwbfuse_store_batches_total") == static_cast<double>(c.batches));
  CHECK(sample(p, "uwbfuse_store_blocked_submits_total") == static_cast<double>(c.blocked_submits));
  CHECK(sample(p, "uwbfuse_store_queue_depth") == 0);
  CHECK(sample(p, "uwbfuse_store_queue_capacity") == 65536);
  CHECK(sample(p, "uwbfuse_store_state", "{state=\"ok\"}") == 1);
  CHECK(sample(p, "uwbfuse_store_state", "{state=\"error\"}") == 0);
  CHECK(p.type.at("uwbfuse_store_batch_seconds") == "histogram");
  CHECK(sample(p, "uwbfuse_store_batch_seconds_count") == static_cast<double>(c.batches));
  CHECK(sample(p, "uwbfuse_store_batch_seconds_bucket", "{le=\"+Inf\"}") == static_cast<double>(c.batches));
  CHECK(sample(p, "uwbfuse_store_batch_seconds_sum") > 0);
  CHECK(p.type.at("uwbfuse_store_fixes_written_total") == "counter");
  CHECK(p.type.at("uwbfuse_store_queue_depth") == "gauge");
  CHECK(sample(p, "uwbfuse_api_responses_total", "{code=\"4xx\"}") == 1);
  CHECK(sample(p, "uwbfuse_ws_dropped_total") == 7);
  CHECK(sample(p, "uwbfuse_ws_clients") == 3);
  // The same document under /api/v1/, which the network layer already routes to the API.
  const auto again = fx.get("/api/v1/metrics");
  CHECK(again.status == 200);
  CHECK(again.content_type == r.content_type);
  CHECK(fx.get("/metrics", {{"x", "1"}}).status == 400);
  // /health's storage numbers are the same registered values.
  const auto h = nlohmann::json::parse(fx.get("/api/v1/health").body);
  CHECK(h["storage"]["written_fixes"] == c.written_fixes);
  CHECK(h["storage"]["queue_capacity"] == 65536);
  CHECK(h["storage"]["retention"]["pruned_fixes"] == 0);
  CHECK(h["storage"]["written_fixes"].is_number_unsigned());
}

TEST_CASE("GET /metrics: uwbfuse_fixes_total counts fixes by source and quality, zeros included", "[api.metrics]") {
  ApiFixture fx;
  // (source, quality) -> fixes submitted: the fixture's 250 are ok, 126 uwb (i % 4 < 2) and 124 fused.
  std::map<std::pair<std::string, std::string>, int> expect{{{"uwb", "ok"}, 126}, {{"fused", "ok"}, 124}};
  const std::tuple<fusion::FixSource, fusion::FixQuality, int> more[] = {
      {fusion::FixSource::Fused, fusion::FixQuality::Degraded, 3}, {fusion::FixSource::Fused, fusion::FixQuality::Reinit, 2},
      {fusion::FixSource::Uwb, fusion::FixQuality::Reinit, 1}, {fusion::FixSource::Uwb, fusion::FixQuality::Degraded, 4}};
  double t = 100;
  for (const auto& [source, quality, n] : more) {
    for (int i = 0; i < n; ++i) {
      auto f = test::make_fix(fx.run, "T5", source, t += 0.1, 1'765'584'100'000);
      f.quality = quality;
      fx.store.submit(f);
    }
    expect[{fusion::to_string(source), fusion::to_string(quality)}] += n;
  }
  // Refused by the store (non-finite t): not a fix it accepted, so not counted.
  auto refused = test::make_fix(fx.run, "T5", fusion::FixSource::Fused, std::nan(""), 1'765'584'100'000);
  refused.quality = fusion::FixQuality::Degraded;
  fx.store.submit(refused);
  fx.store.flush();

  const auto p = parse_exposition(fx.get("/metrics").body);
  CHECK(p.type.at("uwbfuse_fixes_total") == "counter");
  double total = 0;
  int series = 0;
  for (const char* source : {"uwb", "fused"}) {
    for (const char* quality : {"ok", "degraded", "reinit"}) {
      INFO(source << " " << quality);
      const std::string labels = std::string("{source=\"") + source + "\",quality=\"" + quality + "\"}";
      const double v = sample(p, "uwbfuse_fixes_total", labels);
      CHECK(v == expect[{source, quality}]);
      total += v;
      ++series;
    }
  }
  CHECK(series == 6);
  CHECK(expect[{"uwb", "degraded"}] == 4);
  // Every series is one of the six above (no stray labels).
  CHECK(std::count_if(p.samples.begin(), p.samples.end(), [](const auto& s) { return std::get<0>(s) == "uwbfuse_fixes_total"; }) == 6);
  // Nothing failed, so every accepted fix was written.
  CHECK(total == sample(p, "uwbfuse_store_fixes_written_total"));
  CHECK(total == 260);
}
