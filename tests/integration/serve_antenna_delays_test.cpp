// The antenna delays through the real server (docs/commissioning.md, "Antenna-delay calibration"):
// a recording (delayed_recording.py) of T0 standing on P1 with a 25 cm antenna delay, paced in
// real time as `serve --config`'s source. Over loopback HTTP: PUT /api/v1/antenna-delays needs
// admin; once T0's delay is PUT, the UWB-only fixes' error against the point drops; a live
// tag-delay calibration finds the same delay and applies it; after a restart on the same
// database the stored delays are in force again (they win over the file's).
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>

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

constexpr double kPx = 3.0, kPy = 2.0, kPz = 1.0;  // P1, where T0 stands (delayed_recording.py)
constexpr double kTagDelay = 0.25;                  // m

// The mean 3D error of the latest UWB-only fix against P1 over `samples` reads 200 ms apart,
// counting only fixes stamped after `after_ts` (epoch ms): fixes of an engine that has taken a
// change, however long a loaded machine takes to get there (at most 30 s of reads).
double uwb_error(int port, int samples = 10, std::int64_t after_ts = 0) {
  double sum = 0;
  int n = 0;
  for (int i = 0; i < 150 && n < samples; ++i) {
    const auto r = http_get(port, "/api/v1/tags");
    const json tags = json::parse(r.body).at("tags");
    if (!tags.empty() && tags[0].at("last").contains("uwb")) {
      const json& f = tags[0].at("last").at("uwb");
      if (f.at("ts").get<std::int64_t>() > after_ts) {
        sum += std::hypot(f.at("x").get<double>() - kPx, f.at("y").get<double>() - kPy, f.at("z").get<double>() - kPz);
        ++n;
      }
    }
    std::this_thread::sleep_for(200ms);
  }
  REQUIRE(n == samples);
  return sum / n;
}

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

struct Serve {
  ServerProcess process;
  int port = 0;
  Serve(const fs::path& config, const std::string& db)
      : process("/bin/sh", uwbfuse::test::with_stderr(UWBFUSE_BIN, {"serve", "--config", config.string(), "--listen", "127.0.0.1:0",
                                                                     "--db", db})) {
    const auto listening = process.wait_for("listening on", 20s);
    INFO(process.output());
    REQUIRE(listening);
    port = uwbfuse::test::port_from_listening_line(*listening);
  }
  void stop() {
    process.signal(SIGTERM);
    const auto code = process.wait(15s);
    REQUIRE(code);
    CHECK(*code == 0);
  }
};

}  // namespace

TEST_CASE("serve: antenna delays PUT by an admin apply live, are calibrated live and survive a restart", "[delays]") {
  TempDir dir("uwbfuse-delays");
  const fs::path rec = dir.path / "rec.jsonl", site = dir.path / "site.json";
  const std::string gen = std::string("python3 ") + UWBFUSE_SOURCE_DIR + "/tests/integration/delayed_recording.py " + rec.string() +
                          " " + site.string() + " --static --anchor-delays --duration 600 --tag-delay 0.25 --source 'file:" +
                          rec.string() + "?pace=device' > /dev/null";
  REQUIRE(std::system(gen.c_str()) == 0);
  const std::string db = (dir.path / "u.db").string();
  const std::string admin = uwbfuse::test::create_token(UWBFUSE_BIN, db, "admin");
  const std::string reader = uwbfuse::test::create_token(UWBFUSE_BIN, db, "read");

  {
    Serve s(site, db);
    REQUIRE(eventually([&] { return uwbfuse::test::fix_count(s.port, "uwb") > 20; }, 20s));
    const double before = uwb_error(s.port);

    const std::string body = json{{"tags", {{"T0", {{"delta_m", kTagDelay}, {"sigma_m", 0.005}}}}}}.dump();
    CHECK(http_request(s.port, "PUT", "/api/v1/antenna-delays", "", body).status == 401);
    CHECK(http_request(s.port, "PUT", "/api/v1/antenna-delays", reader, body).status == 403);
    const auto bad = http_request(s.port, "PUT", "/api/v1/antenna-delays", admin, R"({"tags":{"T0":{"delta_m":0.25,"ticks":1}}})");
    CHECK(bad.status == 400);
    CHECK(bad.body.find("contradicts delta_m") != std::string::npos);
    const auto put = http_request(s.port, "PUT", "/api/v1/antenna-delays", admin, body);
    INFO(put.body);
    REQUIRE(put.status == 200);
    CHECK(eventually([&] { return uwbfuse::test::health(s.port).at("antenna_delays").at("tags").contains("T0"); }, 5s));
    // The engine restarts on the new delay at its next measurement; give it 1.5 s to settle.
    const double after = uwb_error(s.port, 10, now_ms() + 1500);
    INFO("UWB-only error at P1: " << before << " m without T0's delay, " << after << " m with it");
    std::printf("serve_antenna_delays: UWB-only error at P1 %.3f m without T0's delay, %.3f m with it\n", before, after);
    CHECK(before > 0.1);
    CHECK(after < 0.05);
    CHECK(after < before / 3);
    const std::string metrics = http_get(s.port, "/metrics").body;
    CHECK(metrics.find("uwbfuse_antenna_delay_meters{kind=\"tag\",id=\"T0\"} 0.25") != std::string::npos);

    // The live calibration on P1 (reference point 1) finds the tag's delay from the raw ranges.
    CHECK(http_request(s.port, "POST", "/api/v1/calibration/tag-delay", "", R"({"tag":"T0","point":1,"duration_s":3})").status == 401);
    REQUIRE(http_request(s.port, "POST", "/api/v1/calibration/tag-delay", admin, R"({"tag":"T0","point":1,"duration_s":3})").status == 202);
    json job;
    REQUIRE(eventually([&] {
      job = json::parse(http_get(s.port, "/api/v1/calibration/tag-delay").body);
      return job.at("state") == "done" || job.at("state") == "failed";
    }, 15s));
    INFO(job.dump());
    REQUIRE(job.at("state") == "done");
    const json& d = job.at("result").at("delay");
    CHECK(std::abs(d.at("delta_m").get<double>() - kTagDelay) < 0.01);
    CHECK(http_request(s.port, "POST", "/api/v1/calibration/tag-delay/apply", admin, "").status == 200);
    s.stop();
  }
  {
    // Restarted on the same database with the same file (which has no tag delay): the stored one wins.
    Serve s(site, db);
    const json d = json::parse(http_get(s.port, "/api/v1/antenna-delays").body);
    INFO(d.dump());
    CHECK(std::abs(d.at("tags").at("T0").at("delta_m").get<double>() - kTagDelay) < 0.01);
    CHECK(d.at("tags").at("T0").at("source") == "tag-delay job at P1");
    CHECK(d.at("anchors").at("A2").at("source") == "config");  // the file's, where nothing is stored
    CHECK(d.at("anchors").at("A2").at("delta_m") == 0.12);
    REQUIRE(eventually([&] { return uwbfuse::test::fix_count(s.port, "uwb") > 20; }, 20s));
    // Without T0's delay the error at P1 is about 0.7 m (the first part's `before`); with it a
    // few cm. The mean of 10 single-cycle fixes against 0.1 m tells the two apart without
    // depending on the cycles' noise (a mean of 5 against 0.05 m read 0.052 once).
    CHECK(uwb_error(s.port, 10) < 0.1);
    s.stop();
  }
}
