// The calibration and noise files as the server reads them (server/pipeline/imu_files.h): a known
// T, K, B undone exactly on the way into the engine, the noise densities reaching the IMU filter's
// process noise as the random-walk closed form says, and bad files refused with the file, the
// field and what to do.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "drivers/sim/paper_devices.h"
#include "fusion/filter/imu_filter.h"
#include "fusion/filter/range_track.h"
#include "server/cli/calibrate_imu_text.h"
#include "server/pipeline/fusion_stage.h"
#include "server/pipeline/imu_files.h"
#include "server/pipeline/kit_decoder.h"
#include "server/pipeline/live_config.h"

namespace fs = std::filesystem;
namespace cal = uwbfuse::fusion::calibration;
using uwbfuse::fusion::Mat3;
using uwbfuse::fusion::Vec3;
using uwbfuse::pipeline::ConfigError;
using Catch::Matchers::Contains;

namespace {

struct TempDir {
  fs::path path;
  TempDir() {
    char tmpl[] = "/tmp/uwbfuse-imufiles-XXXXXX";
    path = ::mkdtemp(tmpl);
  }
  ~TempDir() { fs::remove_all(path); }
  fs::path write(const std::string& name, const std::string& text) const {
    std::ofstream(path / name, std::ios::binary) << text;
    return path / name;
  }
};

// A calibration of SI samples, as a slightly misaligned, mis-scaled, biased IMU needs.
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

// What a sensor with calibration c reads for the true value x: X = (T K)^-1 x + B.
Vec3 distort(const cal::TriadCalibration& c, const Vec3& x) { return (c.T * c.K).inverse() * x + c.B; }

}  // namespace

TEST_CASE("a calibration folder of calibrate-imu is read back exactly and undoes a known T, K, B") {
  TempDir dir;
  const cal::ImuCalibration known = known_calibration();
  dir.write("acc.calib", uwbfuse::cli::calib_text::format_calib(known.acc));
  dir.write("gyro.calib", uwbfuse::cli::calib_text::format_calib(known.gyro));
  const cal::ImuCalibration c = uwbfuse::pipeline::load_calibration_dir(dir.path.string());
  CHECK(c.acc.T == known.acc.T);
  CHECK(c.acc.K == known.acc.K);
  CHECK(c.gyro.B == known.gyro.B);
  const Vec3 f(0.3, -0.2, 9.81), w(0.1, 0.4, -0.7);
  CHECK((c.acc.apply(distort(known.acc, f)) - f).norm() < 1e-12);
  CHECK((c.gyro.apply(distort(known.gyro, w)) - w).norm() < 1e-12);
}

TEST_CASE("the fusion stage applies the calibration: distorted samples give the fixes of the true ones") {
  // The simulated kit's measurements (ideal IMU) once as they are, once as a mis-calibrated IMU
  // reads them; the second stage knows the calibration. The fixes must agree.
  const cal::ImuCalibration known = known_calibration();
  uwbfuse::drivers::sim::PaperDevices devices;
  uwbfuse::pipeline::FusionStage ideal, calibrated, uncorrected;
  calibrated.set_imu_calibration("T0", known);
  std::vector<uwbfuse::fusion::Fix> a, b, u;
  for (const auto& anchor : devices.anchor_positions()) {
    ideal.feed(uwbfuse::drivers::Measurement{anchor}, [](auto&&...) {});
    calibrated.feed(uwbfuse::drivers::Measurement{anchor}, [](auto&&...) {});
    uncorrected.feed(uwbfuse::drivers::Measurement{anchor}, [](auto&&...) {});
  }
  std::vector<uwbfuse::drivers::Measurement> measurements;
  {
    uwbfuse::pipeline::KitDecoder decoder(devices);
    uwbfuse::drivers::sim::DeviceEvent ev;
    const uwbfuse::drivers::MeasurementSink keep = [&](const uwbfuse::drivers::Measurement& m) { measurements.push_back(m); };
    while (devices.next(ev) && ev.t < 20.0) decoder.feed(ev, keep);
  }
  std::size_t imu = 0;
  for (const auto& m : measurements) {
    ideal.feed(m, [&](const std::string&, const uwbfuse::fusion::Fix& f) { a.push_back(f); });
    uwbfuse::drivers::Measurement d = m;
    if (auto* s = std::get_if<uwbfuse::drivers::ImuReport>(&d)) {
      s->acc = distort(known.acc, s->acc);
      s->gyro = distort(known.gyro, s->gyro);
      ++imu;
    }
    calibrated.feed(d, [&](const std::string&, const uwbfuse::fusion::Fix& f) { b.push_back(f); });
    uncorrected.feed(d, [&](const std::string&, const uwbfuse::fusion::Fix& f) { u.push_back(f); });
  }
  REQUIRE(imu > 1000);
  REQUIRE(a.size() > 100);
  REQUIRE(a.size() == b.size());
  double worst = 0, worst_uncorrected = 0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, (a[i].p - b[i].p).norm());
  for (std::size_t i = 0; i < std::min(a.size(), u.size()); ++i)
    worst_uncorrected = std::max(worst_uncorrected, (a[i].p - u[i].p).norm());
  CHECK(worst < 1e-6);             // m: the same fixes, up to rounding
  CHECK(worst_uncorrected > 1e-4);  // m: and the distortion does matter without the calibration
}

TEST_CASE("a calibration in raw counts or a malformed .calib is refused, naming the file and what to do") {
  TempDir dir;
  cal::TriadCalibration raw;  // what calibrate-imu fits on raw 16-bit counts (imu_tk's xsens data)
  raw.K = Vec3::Constant(1.0 / 6258).asDiagonal();
  raw.B = Vec3(32768, 32768, 32768);
  const std::string gyro = dir.write("gyro.calib", uwbfuse::cli::calib_text::format_calib(raw)).string();
  const std::string acc = dir.write("acc.calib", uwbfuse::cli::calib_text::format_calib(known_calibration().acc)).string();
  REQUIRE_THROWS_WITH(uwbfuse::pipeline::load_calibration_dir(dir.path.string()),
                      Contains(gyro) && Contains("K[0][0]") && Contains("rad/s") && Contains("SI units"));
  raw.K = Mat3::Identity();
  dir.write("gyro.calib", uwbfuse::cli::calib_text::format_calib(raw));
  REQUIRE_THROWS_WITH(uwbfuse::pipeline::load_calibration_dir(dir.path.string()),
                      Contains(gyro) && Contains("B[0] = 32768") && Contains("not raw counts"));
  dir.write("gyro.calib", "1 0 0\n0 1 0\n0 0 1\n\n1 0 0\n0 1 0\n0 0 1\n\n0\n0\n");
  REQUIRE_THROWS_WITH(uwbfuse::pipeline::load_calibration_dir(dir.path.string()),
                      Contains(gyro) && Contains("found 20"));
  REQUIRE_THROWS_WITH(uwbfuse::pipeline::load_calibration_files(acc, (dir.path / "none.calib").string()),
                      Contains("none.calib") && Contains("--calib-dir"));
}

namespace {

nlohmann::json allan_document(const nlohmann::json& gyro_white, const nlohmann::json& gyro_rw, const nlohmann::json& acc_white,
                              const nlohmann::json& acc_rw) {
  // The shape `uwbfuse allan --out-json` writes (server/cli/allan.cpp), trimmed to what is read.
  return {{"input", "gyro.csv"},
          {"noise",
           {{"format", "uwbfuse-imu-noise/1"},
            {"gyro_white_rad_per_s_per_sqrt_hz", gyro_white},
            {"gyro_bias_rw_rad_per_s2_per_sqrt_hz", gyro_rw},
            {"accel_white_m_per_s2_per_sqrt_hz", acc_white},
            {"accel_bias_rw_m_per_s3_per_sqrt_hz", acc_rw}}}};
}

}  // namespace

TEST_CASE("noise files set the IMU filter's densities; its process noise grows the bias variance by K^2 dt") {
  TempDir dir;
  const nlohmann::json null;
  const auto gyro = dir.write("gyro.json", allan_document({1e-4, 2e-4, 3e-4}, {1e-5, 2e-5, null}, {null, null, null},
                                                          {null, null, null}).dump());
  const auto accel = dir.write("accel.json", allan_document({null, null, null}, {null, null, null}, {2e-3, 2e-3, 3e-3},
                                                            {4e-4, 5e-4, 6e-4}).dump());
  const uwbfuse::fusion::TagConfig base;
  const auto config = uwbfuse::pipeline::engine_config_with_noise({gyro.string(), accel.string()});
  const auto& n = config.imu.noise;
  CHECK(n.gyro_white == Vec3(1e-4, 2e-4, 3e-4));
  CHECK(n.gyro_bias_rw.head<2>() == Vec3(1e-5, 2e-5, 0).head<2>());
  CHECK(n.gyro_bias_rw.z() == base.imu.noise.gyro_bias_rw.z());  // not in the file: the base's
  CHECK(n.accel_white == Vec3(2e-3, 2e-3, 3e-3));
  CHECK(n.accel_bias_rw == Vec3(4e-4, 5e-4, 6e-4));

  // One 10 ms step of a still IMU: bias rows of the transition are identity rows, so the bias
  // covariance grows by exactly the random walk's variance, K^2 * dt.
  using uwbfuse::fusion::filter::RangeTrack;
  const double g = config.imu.gravity, dt = 0.01;
  auto imu_config = config.imu;
  imu_config.init_sigma_gyro_bias = 1e-6;  // rad/s: small, so a 1e-15 increment is far above its ulp
  imu_config.init_sigma_accel_bias = 1e-5;  // m/s^2
  RangeTrack track;
  track.initialise(0.0, RangeTrack::VecN::Zero(), RangeTrack::MatN::Identity() * 0.01, config.track);
  uwbfuse::fusion::filter::ImuFilter filter;
  filter.initialise(0.0, track, 0, uwbfuse::fusion::filter::AttitudePrior{}, imu_config);
  filter.add_imu({0.0, Vec3(0, 0, g), Vec3::Zero()});
  const auto before = filter.state().P;
  filter.add_imu({dt, Vec3(0, 0, g), Vec3::Zero()});
  const auto grown = filter.state().P - before;
  using uwbfuse::fusion::state::kBa;
  using uwbfuse::fusion::state::kBg;
  for (int i = 0; i < 3; ++i) {
    INFO("axis " << i << " gyro bias variance grew by " << grown(kBg + i, kBg + i) << ", accel bias by " << grown(kBa + i, kBa + i));
    CHECK(grown(kBg + i, kBg + i) == Approx(n.gyro_bias_rw[i] * n.gyro_bias_rw[i] * dt).epsilon(1e-9));
    CHECK(grown(kBa + i, kBa + i) == Approx(n.accel_bias_rw[i] * n.accel_bias_rw[i] * dt).epsilon(1e-9));
  }
}

TEST_CASE("bad noise files are errors naming the file and the field") {
  TempDir dir;
  const nlohmann::json null;
  auto error_of = [&](const std::string& text) {
    const auto p = dir.write("noise.json", text);
    try {
      uwbfuse::pipeline::load_noise_file(p.string());
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK_THAT(error_of("{\"noise\": "), Contains("noise.json: not valid JSON"));
  CHECK_THAT(error_of(R"({"noise":{"format":"other"}})"), Contains("noise.format") && Contains("allan --out-json"));
  // 2.21 is the paper's ARW in deg/sqrt(h): given as SI it is no IMU's.
  CHECK_THAT(error_of(allan_document({2.21, 0.9, 0.99}, {null, null, null}, {null, null, null}, {null, null, null}).dump()),
             Contains("noise.gyro_white_rad_per_s_per_sqrt_hz[0] = 2.21") && Contains("SI densities"));
  CHECK_THAT(error_of(allan_document({"x", 1e-4, 1e-4}, {null, null, null}, {null, null, null}, {null, null, null}).dump()),
             Contains("[0]: expected a number or null"));
  CHECK_THAT(error_of(allan_document({1e-4}, {null, null, null}, {null, null, null}, {null, null, null}).dump()),
             Contains("expected [x, y, z]"));
  CHECK_THAT(error_of(allan_document({null, null, null}, {null, null, null}, {null, null, null}, {null, null, null}).dump()),
             Contains("no noise density is given"));
  CHECK_THAT(error_of(R"({"noise":{"format":"uwbfuse-imu-noise/1","gyro_arw":[1,2,3]}})"),
             Contains("noise.gyro_arw: unknown field"));
  CHECK_THAT(error_of("[1,2]"), Contains("expected a JSON object"));
  CHECK_THROWS_WITH(uwbfuse::pipeline::split_file_list("a.json,,b.json", "--noise"), Contains("--noise: expected FILE[,FILE]"));
  CHECK(uwbfuse::pipeline::split_file_list("a.json,b.json", "--noise") == std::vector<std::string>{"a.json", "b.json"});
}

TEST_CASE("a configuration that cannot be read says which file and why, in words") {
  TempDir dir;
  auto error_of = [](const std::string& path) {
    try {
      uwbfuse::pipeline::load_live_config(path);
    } catch (const uwbfuse::pipeline::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string folder = error_of(dir.path.string());
  CHECK(folder.find(dir.path.string() + ": is a folder, not a configuration file") != std::string::npos);
  const auto big = dir.write("big.json", R"({"floor_z": 1e400})");
  const std::string overflow = error_of(big.string());
  INFO(overflow);
  CHECK(overflow.find(big.string() + ": a number is out of range") != std::string::npos);
  CHECK(overflow.find("[json.exception") == std::string::npos);
  const auto broken = dir.write("broken.json", R"({"anchors": [)");
  const std::string syntax = error_of(broken.string());
  CHECK(syntax.find(broken.string() + ": not valid JSON: ") != std::string::npos);
  CHECK(syntax.find("[json.exception") == std::string::npos);
}

TEST_CASE("the configuration names calibration and noise files, relative to its folder") {
  TempDir dir;
  const auto path = dir.write("uwbfuse.json", R"({
    "noise": ["noise/gyro.json", "/abs/accel.json"],
    "sources": [
      {"name": "uwb0", "parser": "trek1000", "transport": "stdin"},
      {"name": "imu0", "parser": "sc-ahrs-100d2", "transport": "serial:/dev/ttyUSB0", "calibration": "calib",
       "silent_after_s": 2.5},
      {"name": "imu1", "parser": "witmotion", "transport": "tcp://127.0.0.1:9", "tag": "T1",
       "calibration": {"acc": "w/acc.calib", "gyro": "/w/gyro.calib"}}
    ],
    "tags": [{"id": "T0"}, {"id": "T1"}]})");
  const auto c = uwbfuse::pipeline::load_live_config(path.string());
  REQUIRE(c.sources.size() == 3);
  CHECK(c.noise == std::vector<std::string>{(dir.path / "noise/gyro.json").string(), "/abs/accel.json"});
  CHECK(c.sources[1].acc_calib == (dir.path / "calib/acc.calib").string());
  CHECK(c.sources[1].gyro_calib == (dir.path / "calib/gyro.calib").string());
  CHECK(c.sources[1].silent_after_s == 2.5);
  CHECK(c.sources[0].silent_after_s == 5.0);
  CHECK(c.sources[2].acc_calib == (dir.path / "w/acc.calib").string());
  CHECK(c.sources[2].gyro_calib == "/w/gyro.calib");
  // Read back from what the run stores.
  const auto again = uwbfuse::pipeline::parse_live_config(uwbfuse::pipeline::to_json(c), "stored");
  CHECK(again.noise == c.noise);
  CHECK(again.sources[2].gyro_calib == c.sources[2].gyro_calib);
  CHECK(again.sources[1].silent_after_s == 2.5);

  auto error_of = [](const std::string& text) {
    try {
      uwbfuse::pipeline::check_live_config(uwbfuse::pipeline::parse_live_config(nlohmann::json::parse(text), "c.json"), "c.json");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK_THAT(error_of(R"({"sources":[{"parser":"trek1000","transport":"stdin","calibration":"d"}]})"),
             Contains("c.json: sources[0].calibration: only IMU sources"));
  CHECK_THAT(error_of(R"({"sources":[{"parser":"witmotion","transport":"stdin","calibration":{"acc":"a"}}]})"),
             Contains("sources[0].calibration.gyro: required"));
  CHECK_THAT(error_of(R"({"sources":[{"parser":"witmotion","transport":"stdin","calibration":3}]})"),
             Contains("sources[0].calibration: expected a folder"));
  CHECK_THAT(error_of(R"({"noise":[1]})"), Contains("c.json: noise[0]: expected a file name"));
  CHECK_THAT(error_of(R"({"sources":[{"parser":"witmotion","transport":"stdin","silent_after_s":-1}]})"),
             Contains("sources[0].silent_after_s: must be from 0 to 3600"));
  CHECK_THAT(error_of(R"({"sources":[{"parser":"dwm1001","transport":"file:/x?pace=device"}]})"),
             Contains("pace=device needs messages with their own timestamps"));
}
