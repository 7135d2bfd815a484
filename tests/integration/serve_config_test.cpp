// The effective estimator configuration of the real `uwbfuse serve`: the site's mirror policy and
// each tag's settings from the configuration file (and the --anchor-plane-side / --floor-z flags)
// reach the run's stored config ("estimator", read back over REST) and the log, one line per tag.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "loopback_client.h"
#include "server_process.h"

using namespace std::chrono_literals;
using nlohmann::json;
using uwbfuse::test::ServerProcess;
using uwbfuse::test::TempDir;
using uwbfuse::test::with_stderr;
namespace fs = std::filesystem;

namespace {

// The server's latest run as GET /api/v1/runs/{id} answers it (the list's last entry is the newest).
json latest_run(int port) {
  const auto list = uwbfuse::test::http_get(port, "/api/v1/runs");
  REQUIRE(list.status == 200);
  const json runs = json::parse(list.body).at("runs");
  REQUIRE(!runs.empty());
  const auto one = uwbfuse::test::http_get(port, "/api/v1/runs/" + std::to_string(runs.back().at("id").get<long>()));
  REQUIRE(one.status == 200);
  const json run = json::parse(one.body);
  CHECK(run == runs.back());  // the list and the single run carry the same config
  return run;
}

// Waits for the server's listening line and returns its port.
int start(ServerProcess& server) {
  const auto listening = server.wait_for("listening on", 20s);
  INFO(server.output());
  REQUIRE(listening);
  return uwbfuse::test::port_from_listening_line(*listening);
}

// A live site with no devices (one source reading an empty file), two tags.
fs::path write_site(const fs::path& dir) {
  const fs::path file = dir / "site.json";
  std::ofstream(file) << R"({
    "anchor_plane_side": "below", "floor_z": 0.2,
    "tags": [{"id": "T0", "tag_height": 1.0, "anchor_plane_side": "above", "imu": false,
              "lever_arm": {"x": 0.1, "y": 0, "z": 0}},
             {"id": "T1"}],
    "sources": [{"parser": "trek1000", "transport": "file:/dev/null"}]})";
  return file;
}

}  // namespace

TEST_CASE("serve --config: the estimator configuration of every tag is stored with the run and logged", "[estimator]") {
  TempDir dir("uwbfuse-estimator");
  const fs::path site = write_site(dir.path);
  ServerProcess server("/bin/sh", with_stderr(UWBFUSE_BIN, {"serve", "--config", site.string(), "--listen", "127.0.0.1:0",
                                                            "--db", (dir.path / "live.db").string()}));
  const int port = start(server);
  const json config = latest_run(port).at("config");
  INFO(config.dump(2));
  // The file as read, written back with its new fields ...
  CHECK(config.at("anchor_plane_side") == "below");
  CHECK(config.at("floor_z") == 0.2);
  CHECK(config.at("tags").at(0).at("tag_height") == 1.0);
  CHECK(config.at("tags").at(0).at("imu") == false);
  CHECK(config.at("tags").at(0).at("anchor_plane_side") == "above");
  // ... and the estimator's settings in full: the default (any tag not listed) and each listed tag.
  const json& est = config.at("estimator");
  const json& fallback = est.at("default");
  CHECK(fallback.at("anchor_plane_side") == "below");
  CHECK(fallback.at("floor_z_m") == 0.2);
  CHECK(fallback.at("tag_height_m").is_null());
  CHECK(fallback.at("use_imu") == true);
  CHECK(fallback.at("imu").at("lever_arm_m") == json::array({0.0, 0.0, 0.0}));
  const json& t0 = est.at("tags").at("T0");
  CHECK(t0.at("anchor_plane_side") == "above");
  CHECK(t0.at("floor_z_m") == 0.2);
  CHECK(t0.at("tag_height_m") == 1.0);
  CHECK(t0.at("use_imu") == false);
  CHECK(t0.at("imu").at("lever_arm_m") == json::array({0.1, 0.0, 0.0}));
  CHECK(est.at("tags").at("T1") == fallback);
  CHECK(est.at("tags").size() == 2);

  // The log: one estimator_config line for the default and one per listed tag.
  CHECK(server.wait_for("estimator_config tag=T1", 5s));
  const std::string out = server.output();
  CHECK(out.find("info estimator_config tag=default config=") != std::string::npos);
  const auto t0_line = out.find("info estimator_config tag=T0 config=");
  REQUIRE(t0_line != std::string::npos);
  CHECK(out.find(R"(\"tag_height_m\":1.0)", t0_line) < out.find('\n', t0_line));
}

TEST_CASE("serve: --anchor-plane-side and --floor-z set the site's mirror policy, in the stored run", "[estimator]") {
  TempDir dir("uwbfuse-estimator");
  SECTION("over the file's site-level fields; a tag's own side still wins") {
    const fs::path site = write_site(dir.path);
    ServerProcess server("/bin/sh", with_stderr(UWBFUSE_BIN, {"serve", "--config", site.string(), "--listen", "127.0.0.1:0",
                                                              "--db", (dir.path / "live.db").string(), "--anchor-plane-side",
                                                              "floor", "--floor-z", "-0.5"}));
    const json est = latest_run(start(server)).at("config").at("estimator");
    INFO(est.dump(2));
    CHECK(est.at("default").at("anchor_plane_side") == "floor");
    CHECK(est.at("default").at("floor_z_m") == -0.5);
    CHECK(est.at("tags").at("T1").at("anchor_plane_side") == "floor");
    CHECK(est.at("tags").at("T0").at("anchor_plane_side") == "above");
    CHECK(est.at("tags").at("T0").at("floor_z_m") == -0.5);
  }
  SECTION("for the simulator") {
    ServerProcess server("/bin/sh", with_stderr(UWBFUSE_BIN, {"serve", "--sim", "paper", "--listen", "127.0.0.1:0", "--db",
                                                              (dir.path / "sim.db").string(), "--anchor-plane-side", "above",
                                                              "--floor-z", "0.1"}));
    const json config = latest_run(start(server)).at("config");
    INFO(config.dump(2));
    CHECK(config.at("sim") == "paper");
    CHECK(config.at("estimator").at("default").at("anchor_plane_side") == "above");
    CHECK(config.at("estimator").at("default").at("floor_z_m") == 0.1);
    CHECK(config.at("estimator").at("tags") == json::object());
  }
}

TEST_CASE("serve: a bad --anchor-plane-side or --floor-z, or a bad tag setting in the file, exits 2 and says why", "[estimator]") {
  TempDir dir("uwbfuse-estimator");
  const fs::path bad_site = dir.path / "bad.json";
  std::ofstream(bad_site) << R"({"tags":[{"id":"T0","anchor_plane_side":"up"}],
                                 "sources":[{"parser":"trek1000","transport":"file:/dev/null"}]})";
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--anchor-plane-side", "up"}, "--anchor-plane-side takes floor (the floor's side, see --floor-z), below or above"},
      {{"--anchor-plane-side"}, "--anchor-plane-side needs a value"},
      {{"--floor-z", "abc"}, "--floor-z: expected a number from"},
      {{"--floor-z", "5000"}, "--floor-z: expected a number from"},
      {{"--config", bad_site.string()}, "tags[0].anchor_plane_side: one of floor, below, above; got \"up\""},
  };
  for (const auto& [flags, expected] : cases) {
    std::vector<std::string> args{"serve", "--listen", "127.0.0.1:0", "--db", (dir.path / "t.db").string()};
    args.insert(args.end(), flags.begin(), flags.end());
    ServerProcess p("/bin/sh", with_stderr(UWBFUSE_BIN, args));
    const auto code = p.wait(20s);
    INFO(p.output());
    REQUIRE(code);
    CHECK(*code == 2);
    CHECK(p.output().find(expected) != std::string::npos);
  }
}
