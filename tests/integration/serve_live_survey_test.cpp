// The live anchor survey through the real server (docs/commissioning.md, "Live survey"): a
// ceiling-cart recording from `uwbfuse simulate` (five anchors ranging each other at 1 Hz per
// pair; its anchor lines removed) is the running source of a real `serve --config` whose anchors
// are configured displaced by a few cm from the recording's true ones. Over loopback HTTP with
// real tokens: POST /api/v1/survey, poll it to done, the surveyed anchors within a few cm of the
// truth in the configured frame, apply, GET anchors answers them, the versions keep the old
// layout and a restore brings it back; refusals without admin, on bad input, on a second apply
// and on a stale survey. And the simulator, which sends no anchor ranges: a clear verdict.
#include <catch2/catch.hpp>

#include <cmath>
#include <csignal>
#include <fstream>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "live_probe.h"
#include "loopback_client.h"
#include "server_process.h"

using namespace std::chrono_literals;
using nlohmann::json;
using uwbfuse::test::eventually;
using uwbfuse::test::http_get;
using uwbfuse::test::http_request;
using uwbfuse::test::ServerProcess;
using uwbfuse::test::TempDir;
namespace fs = std::filesystem;

namespace {

struct Xyz {
  double x, y, z;
};

// m: how the configured layout is off the recording's truth (horizontal only: heights are given).
const std::map<std::string, Xyz> kDisplaced = {
    {"A0", {0.03, -0.03, 0}}, {"A1", {-0.04, 0.03, 0}}, {"A2", {0.04, -0.04, 0}}, {"A3", {-0.04, 0.04, 0}}, {"A4", {0.04, -0.04, 0}}};

// Writes the recording without its anchor lines; returns the anchors they named (the truth).
std::map<std::string, Xyz> record(const fs::path& out) {
  const fs::path full = out.string() + ".full";
  ServerProcess sim(UWBFUSE_BIN, {"simulate", "--scenario", "ceiling-cart", "--seed", "3", "--duration", "200", "--imu",
                                  "off", "--out", full.string()});
  const auto code = sim.wait(60s);
  INFO(sim.output());
  REQUIRE(code == 0);
  std::ifstream in(full);
  std::ofstream dst(out);
  std::map<std::string, Xyz> anchors;
  for (std::string line; std::getline(in, line);) {
    const json m = json::parse(line);
    if (m.at("type") == "anchor")
      anchors[m.at("id")] = {m.at("x"), m.at("y"), m.at("z")};
    else
      dst << line << '\n';
  }
  return anchors;
}

json survey_state(int port) { return json::parse(http_get(port, "/api/v1/survey").body); }

json poll_until_finished(int port, std::chrono::seconds timeout) {
  json s;
  eventually([&] {
    s = survey_state(port);
    return s.at("state") != "collecting" && s.at("state") != "solving";
  }, timeout);
  return s;
}

}  // namespace

TEST_CASE("serve: a live survey of anchor ranges, applied, versioned and restored", "[live_survey]") {
  TempDir dir("uwbfuse-live-survey");
  const fs::path rec = dir.path / "cart.jsonl";
  const auto truth = record(rec);
  REQUIRE(truth.size() == 5);
  json configured = json::array();
  for (const auto& [id, p] : truth) {
    const Xyz& d = kDisplaced.at(id);
    configured.push_back({{"id", id}, {"x", p.x + d.x}, {"y", p.y + d.y}, {"z", p.z + d.z}});
  }
  // The recording plays at 4x its own pace: a 20 s survey takes 5 s of wall time.
  const json config = {{"anchors", configured},
                       {"tags", {{{"id", "T0"}}}},
                       {"sources", {{{"name", "rec"}, {"parser", "jsonl"}, {"transport", "file:" + rec.string() + "?pace=device&speed=4"}}}}};
  const fs::path config_file = dir.path / "site.json";
  std::ofstream(config_file) << config.dump(2);
  const std::string db = (dir.path / "live.db").string();
  const std::string admin = uwbfuse::test::create_token(UWBFUSE_BIN, db, "admin");
  const std::string reader = uwbfuse::test::create_token(UWBFUSE_BIN, db, "read");
  ServerProcess server("/bin/sh", uwbfuse::test::with_stderr(UWBFUSE_BIN, {"serve", "--config", config_file.string(), "--listen",
                                                                             "127.0.0.1:0", "--db", db}));
  const auto listening = server.wait_for("listening on", 20s);
  INFO(server.output());
  REQUIRE(listening);
  const int port = uwbfuse::test::port_from_listening_line(*listening);
  auto post = [&](const std::string& target, const std::string& token, const std::string& body = "") {
    return http_request(port, "POST", target, token, body);
  };

  CHECK(survey_state(port).at("state") == "idle");
  // Admin only; bad input in words.
  CHECK(post("/api/v1/survey", "", R"({"duration_s":20})").status == 401);
  CHECK(post("/api/v1/survey", reader, R"({"duration_s":20})").status == 403);
  const auto zero = post("/api/v1/survey", admin, R"({"duration_s":0})");
  CHECK(zero.status == 400);
  CHECK(zero.body.find("duration_s: expected seconds from 1 to 3600") != std::string::npos);
  CHECK(post("/api/v1/survey", admin, R"({"heights":{"A0":"high"}})").body.find("heights.A0: expected a height in m") !=
        std::string::npos);
  CHECK(post("/api/v1/survey", admin, R"({"length":3})").body.find("length: unknown field") != std::string::npos);
  CHECK(post("/api/v1/survey/apply", admin).status == 409);  // nothing surveyed yet

  const auto started = post("/api/v1/survey", admin, R"({"duration_s":20})");
  INFO(started.body);
  REQUIRE(started.status == 202);
  CHECK(json::parse(started.body).at("state") == "collecting");
  CHECK(post("/api/v1/survey", admin, R"({"duration_s":20})").status == 409);  // one at a time
  CHECK(json::parse(http_get(port, "/api/v1/health").body).at("survey").at("state") == "collecting");

  const json done = poll_until_finished(port, 40s);
  INFO(done.dump(2));
  REQUIRE(done.at("state") == "done");
  CHECK(done.at("progress") == 1.0);
  CHECK(done.at("ranges").get<int>() > 150);  // 10 pairs at 1 Hz for 20 s, less dropouts
  CHECK(done.at("pairs").size() == 10);
  const json& r = done.at("result");
  CHECK(r.at("frame") == "configured");
  CHECK(r.at("frame_fit").at("anchors") == 5);
  // The fit's rms is the configured layout's displacement (~5 cm), not the survey's error.
  CHECK(r.at("frame_fit").at("rms_m").get<double>() > 0.02);
  CHECK(r.at("frame_fit").at("rms_m").get<double>() < 0.08);
  CHECK(r.at("rms_residual_m").get<double>() < 0.02);
  CHECK(std::abs(r.at("bias_m").get<double>() - 0.03) < 0.03);  // the simulator's common bias
  CHECK(r.at("bias_sigma_m").get<double>() > 0);
  REQUIRE(r.at("anchors").size() == 5);
  double worst = 0;
  for (const auto& a : r.at("anchors")) {
    const Xyz& t = truth.at(a.at("id"));
    const double err = std::hypot(a.at("x").get<double>() - t.x, a.at("y").get<double>() - t.y);
    worst = std::max(worst, err);
    CHECK(err < 0.05);
    CHECK(a.at("z").get<double>() == Approx(t.z).margin(1e-9));  // the configured height
    CHECK(a.at("z_from") == "configured");
    CHECK(a.at("sigma_m").at("x").get<double>() > 0);
    CHECK(a.at("sigma_m").at("y").get<double>() > 0);
    // Beside the configured position: the difference is about minus the displacement.
    const Xyz& d = kDisplaced.at(a.at("id"));
    CHECK(std::abs(a.at("difference_m").at("x").get<double>() + d.x) < 0.05);
    CHECK(std::abs(a.at("difference_m").at("y").get<double>() + d.y) < 0.05);
  }
  std::printf("live survey (serve): %d ranges in %.1f s of wall time, worst anchor %.1f cm from the truth, frame fit rms %.1f cm\n",
              done.at("ranges").get<int>(), done.at("elapsed_s").get<double>(), worst * 100,
              r.at("frame_fit").at("rms_m").get<double>() * 100);

  // Apply: admin only, once; the anchors are the survey's, the old layout a version.
  CHECK(post("/api/v1/survey/apply", reader).status == 403);
  const auto applied = post("/api/v1/survey/apply", admin);
  INFO(applied.body);
  REQUIRE(applied.status == 200);
  const json kept = json::parse(applied.body).at("kept_version");
  REQUIRE(kept.is_number());
  const auto again = post("/api/v1/survey/apply", admin);
  CHECK(again.status == 409);
  CHECK(again.body.find("already applied") != std::string::npos);
  const json served = json::parse(http_get(port, "/api/v1/anchors").body).at("anchors");
  REQUIRE(served.size() == 5);
  for (std::size_t k = 0; k < served.size(); ++k) {
    CHECK(served[k].at("id") == configured[k].at("id"));  // the configured order
    for (const auto& a : r.at("anchors"))
      if (a.at("id") == served[k].at("id"))
        for (const char* axis : {"x", "y", "z"})
          CHECK(served[k].at(axis).get<double>() == Approx(a.at(axis).get<double>()).margin(1e-4));
  }
  CHECK(survey_state(port).at("applied") == true);
  const json versions = json::parse(http_get(port, "/api/v1/anchors/versions").body).at("versions");
  REQUIRE(!versions.empty());
  CHECK(versions[0].at("id") == kept);
  CHECK(versions[0].at("reason") == "survey apply");
  CHECK(versions[0].at("anchors") == configured);

  // Restore: admin only; the displaced layout is back, and the surveyed one is now a version.
  const std::string restore = "/api/v1/anchors/versions/" + std::to_string(kept.get<int>()) + "/restore";
  CHECK(post(restore, reader).status == 403);
  CHECK(post("/api/v1/anchors/versions/9999/restore", admin).status == 404);
  const auto restored = post(restore, admin);
  INFO(restored.body);
  REQUIRE(restored.status == 200);
  CHECK(json::parse(http_get(port, "/api/v1/anchors").body).at("anchors") == configured);
  const json after = json::parse(http_get(port, "/api/v1/anchors/versions").body).at("versions");
  REQUIRE(after.size() == versions.size() + 1);
  CHECK(after[0].at("reason") == "restore of version " + std::to_string(kept.get<int>()));

  // A survey whose configured anchors change before the apply is stale.
  REQUIRE(post("/api/v1/survey", admin, R"({"duration_s":4,"bias":false})").status == 202);
  const json second = poll_until_finished(port, 30s);
  INFO(second.dump(2));
  REQUIRE(second.at("state") == "done");
  CHECK(second.at("result").at("bias_estimated") == false);
  json moved = configured;
  moved[0]["x"] = moved[0].at("x").get<double>() + 1.0;
  REQUIRE(http_request(port, "PUT", "/api/v1/anchors", admin, json{{"anchors", moved}}.dump()).status == 200);
  const auto stale = post("/api/v1/survey/apply", admin);
  CHECK(stale.status == 409);
  CHECK(stale.body.find("changed since this survey began") != std::string::npos);
  CHECK(json::parse(http_get(port, "/api/v1/anchors/versions").body).at("versions")[0].at("reason") == "PUT /api/v1/anchors");

  const std::string metrics = http_get(port, "/metrics").body;
  CHECK(metrics.find("\nuwbfuse_survey_jobs_total{outcome=\"done\"} 2\n") != std::string::npos);
  CHECK(metrics.find("\nuwbfuse_survey_ranges_dropped_total{reason=\"over_cap\"} 0\n") != std::string::npos);
  server.signal(SIGTERM);
  CHECK(server.wait(15s) == 0);
}

TEST_CASE("serve: the simulator sends no anchor ranges: a clear verdict; a cancel", "[live_survey]") {
  TempDir dir("uwbfuse-live-survey-sim");
  const std::string db = (dir.path / "sim.db").string();
  const std::string admin = uwbfuse::test::create_token(UWBFUSE_BIN, db, "admin");
  ServerProcess server("/bin/sh", uwbfuse::test::with_stderr(UWBFUSE_BIN, {"serve", "--listen", "127.0.0.1:0", "--db", db}));
  const auto listening = server.wait_for("listening on", 20s);
  INFO(server.output());
  REQUIRE(listening);
  const int port = uwbfuse::test::port_from_listening_line(*listening);

  REQUIRE(http_request(port, "POST", "/api/v1/survey", admin, R"({"duration_s":600})").status == 202);
  const auto cancelled = http_request(port, "DELETE", "/api/v1/survey", admin);
  CHECK(cancelled.status == 200);
  CHECK(poll_until_finished(port, 5s).at("state") == "cancelled");
  CHECK(http_request(port, "DELETE", "/api/v1/survey", admin).status == 409);
  CHECK(http_request(port, "DELETE", "/api/v1/survey", "").status == 401);

  REQUIRE(http_request(port, "POST", "/api/v1/survey", admin, R"({"duration_s":2})").status == 202);
  const json s = poll_until_finished(port, 10s);
  INFO(s.dump(2));
  CHECK(s.at("state") == "failed");
  CHECK(s.at("ranges") == 0);
  const std::string message = s.at("message");
  CHECK(message.rfind("no anchor-to-anchor ranges received in 2 s: the sources give none (TREK1000 `ma` lines", 0) == 0);
  CHECK(message.find("docs/commissioning.md") != std::string::npos);
  CHECK(json::parse(http_get(port, "/api/v1/health").body).at("survey").at("state") == "failed");
  const std::string metrics = http_get(port, "/metrics").body;
  CHECK(metrics.find("\nuwbfuse_survey_jobs_total{outcome=\"failed\"} 1\n") != std::string::npos);
  CHECK(metrics.find("\nuwbfuse_survey_jobs_total{outcome=\"cancelled\"} 1\n") != std::string::npos);
  server.signal(SIGTERM);
  CHECK(server.wait(15s) == 0);
}
