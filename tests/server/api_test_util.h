#pragma once
// Helpers for the REST handler tests: requests, JSON bodies, a store with a run, fixes, reference
// points, and an admin and a read token.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "server/api/api_tokens.h"
#include "server/api/rest_api.h"
#include "server/imu/imu_jobs.h"
#include "server/pipeline/run_controller.h"
#include "server/pipeline/survey_job.h"
#include "server/pipeline/tracking_report.h"
#include "server/cli/serve_delays.h"
#include "server/pipeline/tag_delay_job.h"
#include "store_test_util.h"

namespace uwbfuse::test {

using Query = std::vector<std::pair<std::string, std::string>>;

inline server::HttpRequest request(const std::string& method, const std::string& path, Query query = {},
                                   std::string body = "", std::string authorization = "") {
  server::HttpRequest r;
  r.method = method;
  r.path = path;
  r.query = std::move(query);
  r.body = std::move(body);
  r.authorization = std::move(authorization);
  return r;
}

inline std::string bearer(const std::string& token) { return "Bearer " + token; }

inline nlohmann::json json_body(const server::HttpResponse& r) {
  INFO(r.body);
  REQUIRE(r.content_type == "application/json");
  return nlohmann::json::parse(r.body);
}

struct ApiFixture {
  TempDir dir;
  server::store::SqliteStore store{options_for(dir)};
  pipeline::SurveyJob survey;  // a real one, fed no ranges: a started survey ends in its verdict
  imu::ImuJobs imu_jobs;       // the real IMU job thread (POST /api/v1/imu/...)
  server::api::RestApi api;
  // The run owner as serve has it, here over the store alone (no pipeline runs).
  pipeline::RunController runs{store};
  std::int64_t run = 0;
  std::string admin, reader;
  // The antenna delays as serve runs them (serve_delays.h), over a real tag-delay job; what it
  // posts to the pipeline is kept here.
  pipeline::TagDelayJob tag_delay_job;
  cli::ServeDelays delays{store, {}};
  std::vector<pipeline::AntennaDelays> posted_delays;
  // GET /api/v1/tracking from a real fusion stage, given a second of one tag's ranges.
  pipeline::FusionStage stage;

  explicit ApiFixture(server::api::RestApiOptions options = {})
      : api(store, [] { return nlohmann::json{{"status", "ok"}, {"version", "0.1.0"}, {"uptime_s", 1.5}}; },
            options) {
    api.set_survey(&survey);
    api.set_imu_jobs(&imu_jobs);
    store.put_anchors({{"A0", {0, 0, 0.2}}, {"A1", {1.2, 0, 0.2}}, {"A2", {0, 1.2, 0.2}}});
    store.put_anchors({{"A0", {0, 0, 0.3}}, {"A1", {1.2, 0, 0.3}}, {"A2", {0, 1.2, 0.3}}});  // the first is version 1
    store.put_reference_points({{"P1", {0.9, 0.9, 0.3}}, {"P2", {0.6, 0.9, 0.3}}});
    run = runs.begin("sim paper seed 1", R"({"sim":"paper"})", 1'765'584'000'000);
    api.set_run_control(&runs);
    for (int i = 0; i < 250; ++i) {
      auto f = make_fix(run, i % 2 ? "T1" : "T0", i % 4 < 2 ? fusion::FixSource::Uwb : fusion::FixSource::Fused,
                        i * 0.1, 1'765'584'000'000 + i * 100);
      f.ref_point = i < 100 ? 1 : (i < 200 ? 2 : -1);
      if (f.ref_point > 0) f.err = 0.01 * (i % 13);
      store.submit(f);
    }
    store.flush();
    admin = server::api::create_token(store, server::api::Role::admin, "test admin").token;
    reader = server::api::create_token(store, server::api::Role::read, "test reader").token;
    delays.attach({[this](pipeline::AntennaDelays d) { posted_delays.push_back(std::move(d)); }, &tag_delay_job});
    api.set_antenna_delay_control(&delays);
    const std::vector<drivers::AnchorPosition> anchors = {{"A0", {0, 0, 2.5}}, {"A1", {6, 0, 2.4}}, {"A2", {6, 5, 2.6}}, {"A3", {0, 5, 0.5}}};
    for (const auto& a : anchors) stage.feed(drivers::Measurement{a}, [](auto&&...) {});
    for (int i = 0; i < 10; ++i) {
      drivers::RangeReport r;
      r.t = 0.1 * i;
      r.tag = "T0";
      for (const auto& a : anchors) r.ranges[r.n++] = {a.id, (a.p - fusion::Vec3{2, 2.5, 1}).norm()};
      stage.feed(drivers::Measurement{r}, [](auto&&...) {});
    }
    api.set_tracking_provider([this] {
      return pipeline::tracking_json(pipeline::snapshot_tracking(stage, {}, 1'765'584'100'000), 1'765'584'100'050);
    });
  }

  server::HttpResponse as_admin(const std::string& method, const std::string& path, std::string body = "",
                                Query query = {}) {
    return api.handle(request(method, path, std::move(query), std::move(body), bearer(admin)));
  }
  server::HttpResponse get(const std::string& path, Query query = {}) {
    return api.handle(request("GET", path, std::move(query)));
  }
};

}  // namespace uwbfuse::test
