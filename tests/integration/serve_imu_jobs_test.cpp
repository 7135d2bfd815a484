// The IMU tools run by the server (docs/api.md "IMU tools"): over loopback HTTP with real tokens, a
// real `serve` gets raw recordings made here with known truth (no ../shared needed): a simulated
// multi-position calibration (tests/fusion_calibration's simulator, Xsens-like truth) and white
// gyro noise of known density. POST /api/v1/imu/calibration and /allan, GET /api/v1/imu/jobs/{id}
// polled to done with its progress (never decreasing) and stage; the recovered scale factors and
// noise density within tolerance of the truth; refusals without admin, on a bad field, on a file
// with a malformed line (named), while a job runs (409), for an unknown job (404), and a body over
// --max-upload-bytes (413) while other routes keep --max-body-bytes. Every answer is checked
// against server/api/openapi.json by the client.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "live_probe.h"
#include "loopback_client.h"
#include "multi_position_sim.h"
#include "server_process.h"

using namespace std::chrono_literals;
using nlohmann::json;
using uwbfuse::test::eventually;
using uwbfuse::test::http_request;
using uwbfuse::test::ServerProcess;
using uwbfuse::test::TempDir;
namespace sim = uwbfuse::test::calib;
namespace cal = uwbfuse::fusion::calibration;

namespace {

std::string rows(const cal::TriadSeries& s) {
  std::string out;
  char buf[128];
  for (const auto& x : s) {
    std::snprintf(buf, sizeof buf, "%.4f %.0f %.0f %.0f\n", x.t, x.v(0), x.v(1), x.v(2));
    out += buf;
  }
  return out;
}

// White rate noise of `sigma` rad/s per sample at `rate_hz`: angle random walk N = sigma / sqrt(rate).
std::string white_rates(std::size_t n, double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  std::string out;
  char buf[64];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, "%.6e\n", noise(rng));
    out += buf;
  }
  return out;
}

// Polls the job to its end; every answer's progress is at least the one before.
json follow(int port, std::int64_t id, std::vector<std::string>& stages) {
  json s;
  double last = 0.0;
  bool monotonic = true;
  eventually([&] {
    s = json::parse(http_request(port, "GET", "/api/v1/imu/jobs/" + std::to_string(id)).body);
    const double p = s.at("progress").get<double>();
    monotonic = monotonic && p >= last;
    last = p;
    if (stages.empty() || stages.back() != s.at("stage")) stages.push_back(s.at("stage"));
    return s.at("state") == "done" || s.at("state") == "failed";
  }, 120s);
  CHECK(monotonic);
  return s;
}

}  // namespace

TEST_CASE("serve: IMU calibration and Allan analysis run as server jobs", "[imu_jobs]") {
  TempDir dir("uwbfuse-imu-jobs");
  const std::string db = (dir.path / "imu.db").string();
  const std::string admin = uwbfuse::test::create_token(UWBFUSE_BIN, db, "admin");
  const std::string reader = uwbfuse::test::create_token(UWBFUSE_BIN, db, "read");
  ServerProcess server("/bin/sh", uwbfuse::test::with_stderr(UWBFUSE_BIN, {"serve", "--sim", "paper", "--speed", "1",
                                                                             "--listen", "127.0.0.1:0", "--db", db,
                                                                             "--max-upload-bytes", "6000000"}));
  const auto listening = server.wait_for("listening on", 20s);
  INFO(server.output());
  REQUIRE(listening);
  const int port = uwbfuse::test::port_from_listening_line(*listening);
  auto post = [&](const std::string& target, const std::string& token, const std::string& body) {
    return http_request(port, "POST", target, token, body, 60s);
  };

  const auto truth = sim::xsens_like_truth();
  sim::SimConfig cfg;  // 100 Hz, 50 s static, 30 positions: ~25,000 rows per file
  const auto rec = sim::simulate(cfg, truth);
  const std::string acc = rows(rec.acc), gyro = rows(rec.gyro);
  const json calib_body = {{"acc", acc}, {"gyro", gyro}, {"acc_name", "acc.txt"}, {"gyro_name", "gyro.txt"}};

  SECTION("calibration: roles, bad input, progress, recovered truth, one job at a time") {
    CHECK(post("/api/v1/imu/calibration", "", calib_body.dump()).status == 401);
    CHECK(post("/api/v1/imu/calibration", reader, calib_body.dump()).status == 403);
    json bad = calib_body;
    bad["g_m_s2"] = 0.5;
    auto r = post("/api/v1/imu/calibration", admin, bad.dump());
    CHECK(r.status == 400);
    CHECK(r.body.find("g_m_s2: expected a number of m/s^2 from 1 to 30") != std::string::npos);
    bad = calib_body;
    bad["gyro"] = "0.00 1 2 3\n0.01 1 2 3\n0.02 1 x 3\n";
    r = post("/api/v1/imu/calibration", admin, bad.dump());
    CHECK(r.status == 400);
    INFO(r.body);
    CHECK(r.body.find("gyro (gyro.txt): line 3: column 3 is not a number: 'x'") != std::string::npos);
    bad = calib_body;
    bad.erase("acc");
    CHECK(post("/api/v1/imu/calibration", admin, bad.dump()).body.find("acc: required") != std::string::npos);
    bad = calib_body;
    bad["speed"] = 1;
    CHECK(post("/api/v1/imu/calibration", admin, bad.dump()).body.find("speed: unknown field") != std::string::npos);

    r = post("/api/v1/imu/calibration", admin, calib_body.dump());
    INFO(r.body);
    REQUIRE(r.status == 202);
    const json started = json::parse(r.body);
    CHECK(started.at("kind") == "calibration");
    CHECK(started.at("inputs").at("acc_samples") == rec.acc.size());
    // One at a time: a second start while this one runs is refused, naming it.
    const auto second = post("/api/v1/imu/allan", admin, json{{"rates", white_rates(1000, 0.01, 1)}, {"rate_hz", 100}}.dump());
    if (second.status == 409)
      CHECK(second.body.find("job " + std::to_string(started.at("id").get<int>())) != std::string::npos);
    else
      WARN("the calibration finished before the second start (status " << second.status << ")");

    std::vector<std::string> stages;
    const json done = follow(port, started.at("id"), stages);
    INFO(done.dump().substr(0, 2000));
    REQUIRE(done.at("state") == "done");
    CHECK(done.at("progress") == 1.0);
    const json& rep = done.at("result").at("report");
    for (const char* triad : {"acc", "gyro"}) {
      const auto& t = std::string(triad) == "acc" ? truth.acc : truth.gyro;
      for (int i = 0; i < 3; ++i) {
        const double k = rep.at(triad).at("K").at(i).at(i).get<double>();
        CHECK(std::abs(k / t.K(i, i) - 1.0) < 0.01);  // scale within 1 %
      }
    }
    CHECK(rep.at("inputs").at("acc") == "acc.txt");
    CHECK(done.at("result").at("acc_calib").get<std::string>().size() > 100);
    // Which stages a poll catches depends on the machine's speed (the stage order itself is
    // checked in test_multi_position.cpp); every one caught is a stage the calibration names.
    for (const auto& s : stages)
      CHECK((s == "queued" || s == "starting" || s == "gyroscope fit" || s == "done" ||
             s.rfind("accelerometer fit, k = ", 0) == 0));
    CHECK(stages.back() == "done");
  }

  SECTION("Allan: known white noise density, time column or rate, errors by line") {
    const double sigma = 0.01, rate = 100;  // rad/s per sample, Hz: N = 1e-3 rad/sqrt(s)
    const json body = {{"rates", white_rates(100000, sigma, 7)}, {"rate_hz", rate}, {"name", "gyro_z.txt"}};
    auto r = post("/api/v1/imu/allan", admin, body.dump());
    INFO(r.body.substr(0, 500));
    REQUIRE(r.status == 202);
    std::vector<std::string> stages;
    const json done = follow(port, json::parse(r.body).at("id"), stages);
    REQUIRE(done.at("state") == "done");
    const double n = done.at("result").at("report").at("axes").at(0).at("si").at("angle_random_walk_rad_per_sqrt_s");
    CHECK(std::abs(n / (sigma / std::sqrt(rate)) - 1.0) < 0.1);
    CHECK(done.at("result").at("csv").get<std::string>().rfind("tau,adev_1\n", 0) == 0);
    CHECK(done.at("result").at("report").at("input").at("file") == "gyro_z.txt");

    r = post("/api/v1/imu/allan", admin, json{{"rates", "0.0 0.1\n0.01 0.2\n0.02 0.1 0.3\n0.03 oops\n"}}.dump());
    CHECK(r.status == 400);
    CHECK(r.body.find("line 3: 3 columns where the first data row had 2") != std::string::npos);
    CHECK(r.body.find("line 4: expected numbers") != std::string::npos);
    r = post("/api/v1/imu/allan", admin, json{{"rates", "0.1\n0.2\n"}, {"rate_hz", 100}}.dump());
    CHECK(r.status == 400);
    CHECK(r.body.find("2 samples; the Allan deviation needs at least 3") != std::string::npos);
    r = post("/api/v1/imu/allan", admin, json{{"rates", "1\n2\n3\n"}, {"rate_hz", 100}, {"units", "grad"}}.dump());
    CHECK(json::parse(r.body).at("error").at("message").get<std::string>().find(R"(units: expected one of "rad", "deg", got "grad")") !=
          std::string::npos);
  }

  SECTION("limits: uploads have their own body limit; unknown jobs are 404") {
    // Refused on the header's Content-Length, before any body is read: the header alone is sent.
    const auto head = [&](const std::string& target, std::size_t length) {
      return uwbfuse::test::raw_request(port, "POST " + target + " HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + admin +
                                                  "\r\nContent-Type: application/json\r\nContent-Length: " +
                                                  std::to_string(length) + "\r\n\r\n");
    };
    const auto big = head("/api/v1/imu/allan", 6'000'001);
    CHECK(big.status == 413);
    CHECK(big.body.find("6000000 bytes (--max-upload-bytes)") != std::string::npos);
    // Other routes keep --max-body-bytes (1 MiB); an upload under its limit is read and parsed.
    const auto run = head("/api/v1/runs", 1'100'000);
    CHECK(run.status == 413);
    CHECK(run.body.find("1048576 bytes (--max-body-bytes)") != std::string::npos);
    const auto sized = post("/api/v1/imu/allan", admin, json{{"rates", std::string(3'000'000, '1')}, {"rate_hz", 100}}.dump());
    CHECK(sized.status == 400);  // one 3 MB line: too few samples, but past the 1 MiB limit of other routes
    const auto missing = http_request(port, "GET", "/api/v1/imu/jobs/999");
    CHECK(missing.status == 404);
    CHECK(missing.body.find("no IMU job 999") != std::string::npos);
    // One header-first path for both kinds of large body: the floor plan keeps its own 20 MiB
    // (not --max-upload-bytes), and 413 names the limit that applied.
    const auto plan = uwbfuse::test::raw_request(port, "PUT /api/v1/floorplan HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + admin +
                                                           "\r\nContent-Type: image/png\r\nContent-Length: 20971521\r\n\r\n");
    CHECK(plan.status == 413);
    CHECK(plan.body.find("20971520 bytes (20 MiB)") != std::string::npos);
    // Expect: 100-continue is answered on an upload route too, once the header is accepted (last:
    // the body never comes, and the upload slot is held until the connection ends).
    const auto cont = uwbfuse::test::raw_request(port, "POST /api/v1/imu/allan HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer " + admin +
                                                           "\r\nContent-Type: application/json\r\nExpect: 100-continue\r\nContent-Length: 100\r\n\r\n");
    CHECK(cont.status == 100);
  }
}
