// The real `uwbfuse` binary tuned and edited while it runs: a known IMU calibration undone by
// `replay --calib-dir`, a noise file reaching the engine (`--noise`), bad files refused with the
// file and the field, and an admin's PUT of moved anchors reaching a running `serve` (its fixes
// move with the anchors, no restart), and a read token revoked by `uwbfuse token revoke` in
// another process ending the live stream it opened, and health saying `degraded`, with the reason,
// while ranges arrive without fixes (anchors on one line) or every source fails.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <signal.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "fusion/calibration/imu_calibration.h"
#include "loopback_client.h"
#include "server/cli/calibrate_imu_text.h"
#include "server_process.h"

using namespace std::chrono_literals;
using nlohmann::json;
using uwbfuse::test::http_get;
using uwbfuse::test::ServerProcess;
namespace fs = std::filesystem;
namespace cal = uwbfuse::fusion::calibration;
using uwbfuse::fusion::Vec3;

namespace {

struct TempDir {
  fs::path path;
  TempDir() {
    char tmpl[] = "/tmp/uwbfuse-live-XXXXXX";
    path = ::mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path); }
};

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs the binary to its end: its exit code and what it printed (stdout + stderr).
std::pair<int, std::string> run(const std::string& args) { return uwbfuse::test::run_to_end(UWBFUSE_BIN, args); }

struct CsvFix {
  double t, x, y;
  std::string source;
};

std::vector<CsvFix> read_fixes(const fs::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  REQUIRE(line.rfind("t,tag,source,x,y", 0) == 0);
  std::vector<CsvFix> out;
  while (std::getline(in, line)) {
    std::stringstream s(line);
    std::string t, tag, source, x, y;
    std::getline(s, t, ',');
    std::getline(s, tag, ',');
    std::getline(s, source, ',');
    std::getline(s, x, ',');
    std::getline(s, y, ',');
    out.push_back({std::stod(t), std::stod(x), std::stod(y), source});
  }
  return out;
}

// Largest horizontal distance between the fused fixes of two replays (same count required).
double worst_fused_difference(const std::vector<CsvFix>& a, const std::vector<CsvFix>& b) {
  std::vector<const CsvFix*> fa, fb;
  for (const auto& f : a)
    if (f.source == "fused") fa.push_back(&f);
  for (const auto& f : b)
    if (f.source == "fused") fb.push_back(&f);
  REQUIRE(fa.size() > 100);
  if (fa.size() != fb.size()) return INFINITY;
  double worst = 0;
  for (std::size_t i = 0; i < fa.size(); ++i) worst = std::max(worst, std::hypot(fa[i]->x - fb[i]->x, fa[i]->y - fb[i]->y));
  return worst;
}

cal::ImuCalibration known_calibration() {
  cal::ImuCalibration c;
  c.acc.T = cal::misalignment(0.004, -0.003, 0.006, 0.0, 0.0, 0.0);
  c.acc.K = Vec3(1.02, 0.97, 1.005).asDiagonal();
  c.acc.B = Vec3(0.12, -0.08, 0.25);  // m/s^2
  c.gyro.T = cal::misalignment(0.002, 0.005, -0.004, 0.003, -0.006, 0.001);
  c.gyro.K = Vec3(0.99, 1.03, 1.01).asDiagonal();
  c.gyro.B = Vec3(0.01, -0.02, 0.005);  // rad/s
  return c;
}

// The recording as a mis-calibrated IMU would have produced it: X = (T K)^-1 x + B per sample.
std::string distort_recording(const std::string& jsonl, const cal::ImuCalibration& c) {
  std::stringstream in(jsonl);
  std::string line, out;
  const auto acc_inv = (c.acc.T * c.acc.K).inverse().eval(), gyro_inv = (c.gyro.T * c.gyro.K).inverse().eval();
  std::size_t distorted = 0;
  while (std::getline(in, line)) {
    json j = json::parse(line);
    if (j.value("type", "") == "imu") {
      const Vec3 a = acc_inv * Vec3(j["ax"], j["ay"], j["az"]) + c.acc.B;
      const Vec3 g = gyro_inv * Vec3(j["gx"], j["gy"], j["gz"]) + c.gyro.B;
      j["ax"] = a.x(), j["ay"] = a.y(), j["az"] = a.z();
      j["gx"] = g.x(), j["gy"] = g.y(), j["gz"] = g.z();
      ++distorted;
    }
    out += j.dump() + "\n";
  }
  REQUIRE(distorted > 1000);
  return out;
}

}  // namespace

TEST_CASE("replay --calib-dir undoes a known T, K, B; --noise reaches the engine; bad files exit 2 and say why") {
  TempDir dir;
  const fs::path rec = dir.path / "paper.jsonl", bad_rec = dir.path / "distorted.jsonl";
  REQUIRE(run("simulate --seed 3 --out " + rec.string()).first == 0);
  const cal::ImuCalibration known = known_calibration();
  std::ofstream(bad_rec, std::ios::binary) << distort_recording(read_file(rec), known);
  const fs::path calib = dir.path / "calib";
  fs::create_directories(calib);
  std::ofstream(calib / "acc.calib") << uwbfuse::cli::calib_text::format_calib(known.acc);
  std::ofstream(calib / "gyro.calib") << uwbfuse::cli::calib_text::format_calib(known.gyro);

  const fs::path ideal = dir.path / "ideal.csv", corrected = dir.path / "corrected.csv", raw = dir.path / "raw.csv";
  REQUIRE(run("replay --in " + rec.string() + " --out " + ideal.string()).first == 0);
  const auto [code, out] = run("replay --in " + bad_rec.string() + " --out " + corrected.string() + " --calib-dir " + calib.string());
  INFO(out);
  REQUIRE(code == 0);
  REQUIRE(run("replay --in " + bad_rec.string() + " --out " + raw.string()).first == 0);
  const auto a = read_fixes(ideal), b = read_fixes(corrected), c = read_fixes(raw);
  CHECK(worst_fused_difference(a, b) < 1e-6);  // m: the calibration undid the distortion
  CHECK(worst_fused_difference(a, c) > 1e-3);  // m: which does move the fused fixes

  // A noise file: ten times the paper's gyro white noise changes the fused track, not the UWB one.
  const fs::path noise = dir.path / "gyro-noise.json", noisy = dir.path / "noisy.csv";
  std::ofstream(noise) << json{{"noise", {{"format", "uwbfuse-imu-noise/1"},
                                          {"gyro_white_rad_per_s_per_sqrt_hz", {6.4e-3, 2.6e-3, 2.9e-3}},
                                          {"gyro_bias_rw_rad_per_s2_per_sqrt_hz", {nullptr, nullptr, nullptr}},
                                          {"accel_white_m_per_s2_per_sqrt_hz", {nullptr, nullptr, nullptr}},
                                          {"accel_bias_rw_m_per_s3_per_sqrt_hz", {nullptr, nullptr, nullptr}}}}}
                                .dump(2);
  REQUIRE(run("replay --in " + rec.string() + " --out " + noisy.string() + " --noise " + noise.string()).first == 0);
  const auto n = read_fixes(noisy);
  CHECK(worst_fused_difference(a, n) > 1e-4);
  std::size_t uwb_same = 0, uwb = 0;
  for (std::size_t i = 0, j = 0; i < a.size() && j < n.size();) {
    if (a[i].source != "uwb") { ++i; continue; }
    if (n[j].source != "uwb") { ++j; continue; }
    ++uwb;
    uwb_same += a[i].x == n[j].x && a[i].y == n[j].y;
    ++i, ++j;
  }
  CHECK(uwb > 100);
  CHECK(uwb_same == uwb);

  // Raw-count calibration (imu_tk's bias of 32768 counts) and a noise file in the paper's units.
  cal::TriadCalibration counts;
  counts.B = Vec3::Constant(32768);
  std::ofstream(calib / "gyro.calib") << uwbfuse::cli::calib_text::format_calib(counts);
  const auto [bad_code, bad_out] = run("replay --in " + rec.string() + " --out " + raw.string() + " --calib-dir " + calib.string());
  CHECK(bad_code == 2);
  CHECK(bad_out.find((calib / "gyro.calib").string() + ": B[0] = 32768 is not a bias in rad/s") != std::string::npos);
  std::ofstream(noise) << R"({"noise":{"format":"uwbfuse-imu-noise/1","gyro_white_rad_per_s_per_sqrt_hz":[2.21,0.908,0.989]}})";
  const auto [noise_code, noise_out] = run("replay --in " + rec.string() + " --out " + raw.string() + " --noise " + noise.string());
  CHECK(noise_code == 2);
  CHECK(noise_out.find(noise.string() + ": noise.gyro_white_rad_per_s_per_sqrt_hz[0] = 2.21") != std::string::npos);
  // serve refuses them before it starts, with the same message.
  const auto [serve_code, serve_out] =
      run("serve --uwb trek1000@stdin --imu sc-ahrs-100d2@file:/dev/null --calib-dir " + calib.string() +
          " --listen 127.0.0.1:0 --db " + (dir.path / "s.db").string() + " </dev/null");
  CHECK(serve_code == 2);
  CHECK(serve_out.find("B[0] = 32768 is not a bias in rad/s") != std::string::npos);
}

namespace {

std::pair<int, std::string> http_put(int port, const std::string& target, const std::string& token, const std::string& body) {
  const auto r = uwbfuse::test::http_request(port, "PUT", target, token, body);
  return {static_cast<int>(r.status), r.body};
}

json latest_uwb_fix(int port) {
  const auto r = http_get(port, "/api/v1/tags");
  REQUIRE(r.status == 200);
  const json tags = json::parse(r.body).at("tags");
  REQUIRE(!tags.empty());
  return tags[0].at("last").at("uwb");
}

}  // namespace

TEST_CASE("serve: an admin's PUT of moved anchors reaches the running engines; the fixes follow") {
  TempDir dir;
  const std::string db = (dir.path / "live.db").string();
  const std::string token = uwbfuse::test::create_token(UWBFUSE_BIN, db, "admin");
  REQUIRE(token.size() >= 16);

  ServerProcess server(UWBFUSE_BIN, {"serve", "--speed", "3", "--listen", "127.0.0.1:0", "--db", db});
  const auto listening = server.wait_for("listening on", 20s);
  REQUIRE(listening);
  const int port = uwbfuse::test::port_from_listening_line(*listening);
  const json anchors = json::parse(http_get(port, "/api/v1/anchors").body).at("anchors");
  REQUIRE(anchors.size() >= 3);

  // Wait for UWB fixes on the reference experiment's geometry: inside its ~5 m room.
  json before;
  for (int i = 0; i < 100; ++i) {
    const auto r = http_get(port, "/api/v1/tags");
    if (r.status == 200 && !json::parse(r.body).at("tags").empty()) {
      before = latest_uwb_fix(port);
      if (!before.is_null()) break;
    }
    std::this_thread::sleep_for(100ms);
  }
  REQUIRE(before.is_object());
  CHECK(std::abs(before.at("x").get<double>()) < 10.0);

  // Every anchor 20 m further along x: the same ranges now put the tag 20 m further too.
  json moved = anchors;
  for (auto& a : moved) a["x"] = a.at("x").get<double>() + 20.0;
  const auto [status, body] = http_put(port, "/api/v1/anchors", token, json{{"anchors", moved}}.dump());
  INFO(body);
  REQUIRE(status == 200);
  bool followed = false;
  json after;
  for (int i = 0; i < 50 && !followed; ++i) {
    std::this_thread::sleep_for(100ms);
    after = latest_uwb_fix(port);
    followed = after.is_object() && after.at("x").get<double>() > 15.0;
  }
  INFO("before " << before.dump() << " after " << after.dump());
  CHECK(followed);
  CHECK(std::abs(after.at("x").get<double>() - 20.0 - before.at("x").get<double>()) < 3.0);  // m: moved with the anchors

  // Without a token the same PUT is refused and nothing moves back.
  CHECK(http_put(port, "/api/v1/anchors", "wrong", json{{"anchors", anchors}}.dump()).first == 401);
  std::this_thread::sleep_for(300ms);
  CHECK(latest_uwb_fix(port).at("x").get<double>() > 15.0);
  server.signal(SIGTERM);
  const auto code = server.wait(15s);
  REQUIRE(code);
  CHECK(*code == 0);
}

TEST_CASE("serve: `uwbfuse token revoke` in another process ends the streams of that token (1008)") {
  TempDir dir;
  const std::string db = (dir.path / "tokens.db").string();
  const auto [code, out] = run("token create --role read --name wall --db " + db);
  REQUIRE(code == 0);
  std::string token, id;
  {
    std::stringstream s(out);
    for (std::string line; std::getline(s, line);) {
      if (!line.empty() && line.find(' ') == std::string::npos) token = line;
      if (const auto at = line.find("created token "); at != std::string::npos)
        id = line.substr(at + 14, line.find(' ', at + 14) - at - 14);
    }
  }
  INFO(out);
  REQUIRE(token.size() >= 16);
  REQUIRE(!id.empty());
  std::string ops;  // a second read token, for the health check after the first is revoked
  {
    const auto [ops_code, ops_out] = run("token create --role read --name ops --db " + db);
    REQUIRE(ops_code == 0);
    std::stringstream s(ops_out);
    for (std::string line; std::getline(s, line);)
      if (!line.empty() && line.find(' ') == std::string::npos) ops = line;
  }
  REQUIRE(ops.size() >= 16);

  ServerProcess server(UWBFUSE_BIN, {"serve", "--speed", "3", "--listen", "127.0.0.1:0", "--db", db,
                                     "--require-read-token"});
  const auto listening = server.wait_for("listening on", 20s);
  REQUIRE(listening);
  const int port = uwbfuse::test::port_from_listening_line(*listening);
  uwbfuse::test::WsClient stream(port, "/api/v1/stream?token=" + token);
  int before = 0;
  for (; before < 3 && stream.read(5s); ++before) {
  }
  REQUIRE(before == 3);  // fixes stream on the read token

  const auto [revoke_code, revoke_out] = run("token revoke " + id + " --db " + db);
  INFO(revoke_out);
  REQUIRE(revoke_code == 0);
  const auto revoked_at = std::chrono::steady_clock::now();
  int after = 0;
  while (stream.read(5s) && std::chrono::steady_clock::now() - revoked_at < 5s) ++after;
  CHECK(std::chrono::steady_clock::now() - revoked_at < 5s);  // closed, not timed out
  CHECK(stream.close_code() == 1008);
  // The fixes of the last half second or so may still arrive, not the stream's remaining life.
  CHECK(after < 200);
  const auto health = json::parse(http_get(port, "/api/v1/health?token=" + ops).body);
  INFO(health.dump());
  CHECK(health.at("websocket").at("closed_revoked") == 1);
}

namespace {

json health_of(int port) {
  const auto r = http_get(port, "/api/v1/health");
  REQUIRE(r.status == 200);
  return json::parse(r.body);
}

// Polls health until `pred` holds (or 40 s pass: a guard against hanging).
json health_until(int port, const std::function<bool(const json&)>& pred) {
  json h;
  for (int i = 0; i < 400; ++i) {
    h = health_of(port);
    if (pred(h)) break;
    std::this_thread::sleep_for(100ms);
  }
  return h;
}

}  // namespace

TEST_CASE("serve: health is degraded, with the reason, while ranges arrive but no fix is made") {
  TempDir dir;
  const std::string db = (dir.path / "stall.db").string();
  const std::string token = uwbfuse::test::create_token(UWBFUSE_BIN, db, "admin");
  ServerProcess server(UWBFUSE_BIN, {"serve", "--speed", "2", "--listen", "127.0.0.1:0", "--db", db});
  const auto listening = server.wait_for("listening on", 20s);
  REQUIRE(listening);
  const int port = uwbfuse::test::port_from_listening_line(*listening);
  const json anchors = json::parse(http_get(port, "/api/v1/anchors").body).at("anchors");
  // Fixes are being made on the right anchors.
  json h = health_until(port, [](const json& x) { return x.at("storage").at("written_fixes").get<int>() > 0; });
  CHECK(h.at("status") == "ok");
  CHECK_FALSE(h.contains("reasons"));

  // The three anchors on one line: the same ranges fix no position any more.
  json line = anchors;
  for (std::size_t i = 0; i < line.size(); ++i) {
    line[i]["x"] = 1.2 * static_cast<double>(i);
    line[i]["y"] = 0.0;
  }
  REQUIRE(http_put(port, "/api/v1/anchors", token, json{{"anchors", line}}.dump()).first == 200);
  h = health_until(port, [](const json& x) { return x.at("status") == "degraded"; });
  INFO(h.dump());
  REQUIRE(h.at("status") == "degraded");
  const std::string reason = h.at("reason");
  CHECK_THAT(reason, Catch::StartsWith("no trustworthy fix for 1"));  // 10 s or more
  CHECK_THAT(reason, Catch::Contains("while ranges arrive"));
  CHECK_THAT(reason, Catch::Contains("not on one line"));
  CHECK(h.at("reasons").size() == 1);

  // The anchors put back: fixes again, and the status with them.
  REQUIRE(http_put(port, "/api/v1/anchors", token, json{{"anchors", anchors}}.dump()).first == 200);
  h = health_until(port, [](const json& x) { return x.at("status") == "ok"; });
  INFO(h.dump());
  CHECK(h.at("status") == "ok");
}

TEST_CASE("serve: health is degraded, naming the source and its error, while every source fails") {
  TempDir dir;
  // A port nothing listens on: the TCP source keeps failing to connect and backs off.
  int closed_port = 0;
  {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
    socklen_t len = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    closed_port = ntohs(a.sin_port);
    ::close(fd);
  }
  ServerProcess server(UWBFUSE_BIN, {"serve", "--listen", "127.0.0.1:0", "--db", (dir.path / "f.db").string(),
                                     "--uwb", "trek1000@tcp://127.0.0.1:" + std::to_string(closed_port)});
  const auto listening = server.wait_for("listening on", 20s);
  REQUIRE(listening);
  const int port = uwbfuse::test::port_from_listening_line(*listening);
  const json h = health_until(port, [](const json& x) { return x.at("status") == "degraded"; });
  INFO(h.dump());
  REQUIRE(h.at("status") == "degraded");
  const std::string reason = h.at("reason");
  CHECK_THAT(reason, Catch::StartsWith("every source is failing: uwb0 "));
  CHECK_THAT(reason, Catch::Contains("127.0.0.1:" + std::to_string(closed_port)));
  CHECK_THAT(reason, Catch::Contains("check the devices"));
}
