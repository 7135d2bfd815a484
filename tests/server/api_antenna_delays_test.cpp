// GET/PUT /api/v1/antenna-delays and the live tag-delay calibration routes over a real store, the
// real ServeDelays and a real TagDelayJob fed simulated ranges with a known tag delay.
#include "api_test_util.h"

#include "fusion/survey/antenna_delay.h"

using namespace uwbfuse;
using nlohmann::json;
using test::ApiFixture;

namespace {

// The fixture's anchors (api_test_util.h) and P1, where the tag stands.
const std::vector<drivers::AnchorPosition> kAnchors = {{"A0", {0, 0, 0.3}}, {"A1", {1.2, 0, 0.3}}, {"A2", {0, 1.2, 0.3}}};
const fusion::Vec3 kP1{0.9, 0.9, 0.3};

// 10 Hz range epochs of T0 at P1 over `seconds`, each range long by the anchor's and the tag's delay.
void feed_tag_at_p1(pipeline::TagDelayJob& job, double seconds, double tag_delay, const pipeline::AntennaDelays& in_force,
                    const std::vector<double>& anchor_delay) {
  for (int i = 0; i <= static_cast<int>(seconds * 10) + 1 && job.active(); ++i) {
    drivers::RangeReport r;
    r.t = 100.0 + 0.1 * i;
    r.tag = "T0";
    for (std::size_t k = 0; k < kAnchors.size(); ++k)
      r.ranges[r.n++] = {kAnchors[k].id, (kAnchors[k].p - kP1).norm() + anchor_delay[k] + tag_delay + 0.002 * ((i + k) % 3 - 1.0)};
    job.observe(drivers::Measurement{r}, kAnchors, in_force);
  }
}

}  // namespace

TEST_CASE("antenna delays: PUT needs admin, is validated, stored and posted; GET reports m, cm and ticks", "[api.delays]") {
  ApiFixture fx;
  CHECK(test::json_body(fx.get("/api/v1/antenna-delays"))["anchors"].empty());
  const std::string body = R"({"anchors":{"A0":{"delta_m":0.031,"sigma_m":0.004}},"tags":{"T0":{"ticks":64}}})";
  CHECK(fx.api.handle(test::request("PUT", "/api/v1/antenna-delays", {}, body)).status == 401);
  CHECK(fx.api.handle(test::request("PUT", "/api/v1/antenna-delays", {}, body, test::bearer(fx.reader))).status == 403);
  CHECK(fx.store.antenna_delays().empty());
  CHECK(fx.posted_delays.empty());

  const auto bad = fx.as_admin("PUT", "/api/v1/antenna-delays", R"({"anchors":{"A0":{"delta_m":0.031,"ticks":20}}})");
  CHECK(bad.status == 400);
  CHECK_THAT(bad.body, Catch::Contains("anchors.A0.ticks: contradicts delta_m"));
  CHECK(fx.as_admin("PUT", "/api/v1/antenna-delays", "{}").status == 400);
  CHECK(fx.as_admin("PUT", "/api/v1/antenna-delays", "[1]").status == 400);
  CHECK(fx.store.antenna_delays().empty());

  const auto ok = fx.as_admin("PUT", "/api/v1/antenna-delays", body);
  REQUIRE(ok.status == 200);
  const json got = test::json_body(fx.get("/api/v1/antenna-delays"));
  CHECK(got["anchors"]["A0"]["delta_cm"] == 3.1);
  CHECK(got["anchors"]["A0"]["sigma_cm"] == 0.4);
  CHECK(got["tags"]["T0"]["ticks"] == 64.0);
  CHECK(got["tags"]["T0"]["delta_m"].get<double>() == Approx(64 * fusion::survey::kDw1000TickMetres).margin(1e-6));
  CHECK(got["tags"]["T0"]["source"] == "PUT /api/v1/antenna-delays");
  REQUIRE(fx.posted_delays.size() == 1);
  CHECK(fx.posted_delays[0].anchors.at("A0").delta_m == 0.031);
  REQUIRE(fx.store.antenna_delays().size() == 2);

  // A second PUT changes only the devices it names.
  REQUIRE(fx.as_admin("PUT", "/api/v1/antenna-delays", R"({"anchors":{"A1":{"delta_m":-0.01}}})").status == 200);
  REQUIRE(fx.posted_delays.size() == 2);
  CHECK(fx.posted_delays[1].anchors.size() == 2);
  CHECK(fx.posted_delays[1].tags.at("T0").delta_m == Approx(64 * fusion::survey::kDw1000TickMetres).margin(1e-6));

  // The next serve starts with the stored rows over the file's section.
  pipeline::AntennaDelays file;
  file.anchors["A0"] = {0.5, 0, "config"};
  file.anchors["A2"] = {0.07, 0, "config"};
  cli::ServeDelays next(fx.store, file);
  CHECK(next.initial().anchors.at("A0").delta_m == 0.031);  // the database wins for A0
  CHECK(next.initial().anchors.at("A2").delta_m == 0.07);   // the file's, where the database has none
  CHECK(next.initial().anchors.at("A1").delta_m == -0.01);
}

TEST_CASE("tag-delay calibration: start, progress, result within its sigma, apply", "[api.delays]") {
  ApiFixture fx;
  // Anchor delays in force first: the job must subtract them, leaving the tag's own.
  const std::vector<double> anchor_delay = {0.02, -0.015, 0.04};
  REQUIRE(fx.as_admin("PUT", "/api/v1/antenna-delays",
                      R"({"anchors":{"A0":{"delta_m":0.02},"A1":{"delta_m":-0.015},"A2":{"delta_m":0.04}}})").status == 200);
  const pipeline::AntennaDelays in_force = fx.posted_delays.back();

  CHECK(fx.as_admin("POST", "/api/v1/calibration/tag-delay/apply").status == 409);  // nothing to apply yet
  CHECK(fx.api.handle(test::request("POST", "/api/v1/calibration/tag-delay", {}, R"({"tag":"T0","point":1})")).status == 401);
  CHECK_THAT(fx.as_admin("POST", "/api/v1/calibration/tag-delay", R"({"tag":"T0","point":9})").body,
             Catch::Contains("no reference point 9"));
  CHECK_THAT(fx.as_admin("POST", "/api/v1/calibration/tag-delay", R"({"tag":"T0","point":1,"duration_s":0.1})").body,
             Catch::Contains("duration_s: expected a number of seconds from 1 to 600"));
  CHECK_THAT(fx.as_admin("POST", "/api/v1/calibration/tag-delay", R"({"tag":"T0","point":{"x":1,"y":2}})").body,
             Catch::Contains("point.z: expected a number"));
  CHECK_FALSE(fx.tag_delay_job.active());

  const auto started = fx.as_admin("POST", "/api/v1/calibration/tag-delay", R"({"tag":"T0","point":1,"duration_s":5})");
  REQUIRE(started.status == 202);
  CHECK(test::json_body(started)["state"] == "waiting");
  CHECK(fx.as_admin("POST", "/api/v1/calibration/tag-delay", R"({"tag":"T0","point":1})").status == 409);  // one at a time
  feed_tag_at_p1(fx.tag_delay_job, 2.0, 0.0, in_force, anchor_delay);  // partway: no result yet
  json s = test::json_body(fx.get("/api/v1/calibration/tag-delay"));
  CHECK(s["state"] == "collecting");
  CHECK(s["elapsed_s"].get<double>() == Approx(2.0).margin(0.15));
  CHECK(s["ranges"].get<int>() >= 60);

  // A fresh job with a 25 cm tag delay: it comes back within its sigma and within 1 cm.
  fx.tag_delay_job.cancel();
  REQUIRE(fx.as_admin("POST", "/api/v1/calibration/tag-delay", R"({"tag":"T0","point":1,"duration_s":5})").status == 202);
  feed_tag_at_p1(fx.tag_delay_job, 5.0, 0.25, in_force, anchor_delay);
  s = test::json_body(fx.get("/api/v1/calibration/tag-delay"));
  REQUIRE(s["state"] == "done");
  const json& delay = s["result"]["delay"];
  INFO(s.dump());
  CHECK(std::abs(delay["delta_m"].get<double>() - 0.25) < 0.01);
  CHECK(std::abs(delay["delta_m"].get<double>() - 0.25) <= std::max(3 * delay["sigma_m"].get<double>(), 0.003));
  CHECK(delay["ticks"].get<double>() == Approx(0.25 / fusion::survey::kDw1000TickMetres).margin(2.5));
  CHECK(s["result"]["good"] == true);
  CHECK_THAT(s["result"]["verdict"].get<std::string>(), Catch::Contains("T0's antenna delay is +25."));
  for (const auto& a : s["result"]["anchors"]) CHECK(std::abs(a["residual_bias_cm"].get<double>()) < 1.0);

  const auto applied = fx.as_admin("POST", "/api/v1/calibration/tag-delay/apply");
  REQUIRE(applied.status == 200);
  CHECK(fx.posted_delays.back().tags.at("T0").delta_m == Approx(0.25).margin(0.01));
  CHECK(fx.posted_delays.back().anchors.size() == 3);  // the anchors' delays kept
  bool stored = false;
  for (const auto& r : fx.store.antenna_delays())
    stored = stored || (r.kind == "tag" && r.id == "T0" && r.source == "tag-delay job at P1");
  CHECK(stored);
}

TEST_CASE("tag-delay calibration: no ranges of the tag is a failure in words, not a hang", "[api.delays]") {
  ApiFixture fx;
  REQUIRE(fx.as_admin("POST", "/api/v1/calibration/tag-delay", R"({"tag":"T9","point":1,"duration_s":2})").status == 202);
  for (int i = 0; i < 200 && fx.tag_delay_job.active(); ++i) {
    drivers::RangeReport r;  // another tag's ranges only
    r.t = 0.1 * i;
    r.tag = "T0";
    r.ranges[r.n++] = {"A0", 1.0};
    fx.tag_delay_job.observe(drivers::Measurement{r}, kAnchors, {});
  }
  const json s = test::json_body(fx.get("/api/v1/calibration/tag-delay"));
  CHECK(s["state"] == "failed");
  CHECK_THAT(s["error"].get<std::string>(), Catch::Contains("no ranges of T9 arrived"));
}
