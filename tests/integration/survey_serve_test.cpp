// The file `uwbfuse survey` writes is a configuration `serve --config` loads as it is: a real
// survey of a simulated site's anchor ranges, then a real serve on a free loopback port whose
// /api/v1/anchors answers the surveyed anchors and whose stored run keeps their sigmas.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "loopback_client.h"
#include "server_process.h"

using namespace std::chrono_literals;
using nlohmann::json;
using uwbfuse::test::ServerProcess;
using uwbfuse::test::TempDir;
using uwbfuse::test::with_stderr;
namespace fs = std::filesystem;

namespace {

// Runs `uwbfuse ARGS...` to its end; its exit status, its output (stderr merged) in *output.
int run_tool(const std::vector<std::string>& args, std::string* output = nullptr) {
  ServerProcess p("/bin/sh", with_stderr(UWBFUSE_BIN, args));
  const auto code = p.wait(120s);
  if (output) *output = p.output();
  INFO(p.output());
  REQUIRE(code.has_value());
  return *code;
}

json read_json(const fs::path& file) {
  std::ifstream in(file);
  REQUIRE(in);
  return json::parse(in);
}

}  // namespace

TEST_CASE("serve --config loads a survey's output and serves the surveyed anchors", "[survey]") {
  TempDir dir("uwbfuse-survey");
  const fs::path rec = dir.path / "cart.jsonl", site = dir.path / "site.json";
  REQUIRE(run_tool({"simulate", "--scenario", "ceiling-cart", "--seed", "3", "--imu", "off", "--duration", "90", "--out",
                    rec.string()}) == 0);
  std::string summary;
  REQUIRE(run_tool({"survey", "--in", rec.string(), "--out", site.string()}, &summary) == 0);
  INFO(summary);
  CHECK(summary.find("survey: wrote " + site.string()) != std::string::npos);
  const json surveyed = read_json(site);
  REQUIRE(surveyed.at("anchors").size() == 5);
  CHECK(surveyed.at("version") == 1);
  CHECK(surveyed.at("survey").at("pairs").size() >= 5);

  SECTION("with a source added on the command line, serve starts and answers the surveyed anchors") {
    ServerProcess server("/bin/sh", with_stderr(UWBFUSE_BIN, {"serve", "--config", site.string(), "--uwb",
                                                              "trek1000@file:/dev/null", "--listen", "127.0.0.1:0",
                                                              "--db", (dir.path / "live.db").string()}));
    const auto listening = server.wait_for("listening on", 20s);
    INFO(server.output());
    REQUIRE(listening);
    const int port = uwbfuse::test::port_from_listening_line(*listening);

    const auto got = uwbfuse::test::http_get(port, "/api/v1/anchors");
    REQUIRE(got.status == 200);
    const json served = json::parse(got.body).at("anchors");
    INFO(got.body);
    REQUIRE(served.size() == surveyed.at("anchors").size());
    for (std::size_t k = 0; k < served.size(); ++k) {
      const json& want = surveyed.at("anchors").at(k);
      CHECK(served[k].at("id") == want.at("id"));
      for (const char* axis : {"x", "y", "z"}) CHECK(served[k].at(axis).get<double>() == Approx(want.at(axis).get<double>()).margin(1e-9));
    }
    // The first anchor at the survey frame's origin, the second on +x: what the site file says.
    CHECK(served[0].at("x") == 0.0);
    CHECK(served[1].at("y") == 0.0);
    CHECK(served[1].at("x").get<double>() > 1.0);

    // The run's stored configuration keeps each anchor's sigma, not the survey record.
    const json runs = json::parse(uwbfuse::test::http_get(port, "/api/v1/runs").body).at("runs");
    REQUIRE(!runs.empty());
    const json& config = runs.back().at("config");
    INFO(config.dump(2));
    REQUIRE(config.at("anchors").size() == served.size());
    for (std::size_t k = 0; k < served.size(); ++k)
      CHECK(config.at("anchors").at(k).at("sigma") == surveyed.at("anchors").at(k).at("sigma"));
    CHECK(!config.contains("survey"));
    CHECK(uwbfuse::test::http_get(port, "/api/v1/health").status == 200);
  }

  SECTION("alone it runs, serves the surveyed anchors, and says in health that nothing is tracked") {
    ServerProcess server("/bin/sh", with_stderr(UWBFUSE_BIN, {"serve", "--config", site.string(), "--listen",
                                                              "127.0.0.1:0", "--db", (dir.path / "x.db").string()}));
    const auto listening = server.wait_for("listening on", 20s);
    INFO(server.output());
    REQUIRE(listening);
    const int port = uwbfuse::test::port_from_listening_line(*listening);
    REQUIRE(server.wait_for("note: no sources configured", 10s));
    const json served = json::parse(uwbfuse::test::http_get(port, "/api/v1/anchors").body).at("anchors");
    CHECK(served.size() == surveyed.at("anchors").size());
    const auto health = uwbfuse::test::http_get(port, "/api/v1/health");
    REQUIRE(health.status == 200);
    const json h = json::parse(health.body);
    CHECK(h.at("status") == "degraded");
    CHECK(h.at("reason").get<std::string>().find("add \"sources\"") != std::string::npos);
  }

  SECTION("a survey field serve does not know is still an error, named") {
    json bad = surveyed;
    bad["anchors"][1]["sigma"]["w"] = 0.1;
    std::ofstream(dir.path / "bad.json") << bad.dump(2);
    std::string out;
    CHECK(run_tool({"serve", "--config", (dir.path / "bad.json").string(), "--uwb", "trek1000@file:/dev/null", "--listen",
                    "127.0.0.1:0", "--db", (dir.path / "y.db").string()},
                   &out) == 2);
    CHECK(out.find("anchors[1].sigma.w: unknown field (accepted here: x, y, z)") != std::string::npos);
  }
}
