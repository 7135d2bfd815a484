// `uwbfuse allan` end to end: the real binary on files written here, its CSV and JSON read back.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>

#include "fusion/sim/random.h"

namespace fs = std::filesystem;

namespace {

struct Run {
  int code;
  std::string out, err;
};

class Scratch {
 public:
  Scratch() : dir_(fs::temp_directory_path() / ("uwbfuse_allan_cli_" + std::to_string(::getpid()))) {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  ~Scratch() { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  void write(const std::string& name, const std::string& text) const { std::ofstream(path(name)) << text; }
  std::string read(const std::string& name) const {
    std::ifstream in(path(name));
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  Run allan(const std::string& options) const {
    const std::string cmd = std::string("'") + UWBFUSE_BIN + "' allan " + options + " > '" + path("stdout") +
                            "' 2> '" + path("stderr") + "'";
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read("stdout"), read("stderr")};
  }

 private:
  fs::path dir_;
};

}  // namespace

TEST_CASE("allan CLI: time column, three axes, comments, header and bad lines", "[allan][cli]") {
  Scratch s;
  const double fs_hz = 100, n_density = 2e-3;  // white rate noise, rad/s/sqrt(Hz)
  uwbfuse::fusion::sim::Rng rng(9);
  std::ostringstream text;
  text << "# a gyro at rest\n t gx gy gz\n";
  const int rows = 200000;
  for (int i = 0; i < rows; ++i) {
    text << i / fs_hz;
    for (int a = 0; a < 3; ++a) text << ' ' << (a + 1) * n_density * std::sqrt(fs_hz) * rng.normal();
    text << "   # comment\n";
    if (i == 500) text << "1.0 2.0 oops 3.0\n";
    if (i == 900) text << "1.0 2.0\n";
  }
  s.write("in.txt", text.str());
  const Run r = s.allan("--in " + s.path("in.txt") + " --out-csv " + s.path("a.csv") + " --out-json " + s.path("a.json"));
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK(r.err.find("line 504") != std::string::npos);  // 2 leading lines + 501 rows + the bad one
  CHECK(r.err.find("taken as a header") != std::string::npos);
  const auto j = nlohmann::json::parse(s.read("a.json"));
  CHECK(j["input"]["samples"] == rows);
  CHECK(j["input"]["bad_lines"] == 2);
  CHECK(j["input"]["sample_rate_hz"].get<double>() == Approx(100.0).epsilon(1e-9));
  REQUIRE(j["axes"].size() == 3);
  for (int a = 0; a < 3; ++a) {
    const double n_true = (a + 1) * n_density;
    CHECK(j["axes"][a]["si"]["angle_random_walk_rad_per_sqrt_s"].get<double>() == Approx(n_true).epsilon(0.1));
    CHECK(j["axes"][a]["paper"]["angle_random_walk_deg_per_sqrt_h"].get<double>() ==
          Approx(n_true * 180 / std::numbers::pi * 60).epsilon(0.1));
    CHECK(j["axes"][a]["si"]["rate_random_walk_rad_per_s_per_sqrt_s"].is_null());
    CHECK(j["noise"]["gyro_white_rad_per_s_per_sqrt_hz"][a] == j["axes"][a]["si"]["angle_random_walk_rad_per_sqrt_s"]);
  }
  CHECK(j["noise"]["format"] == "uwbfuse-imu-noise/1");
  CHECK(j["noise"]["accel_white_m_per_s2_per_sqrt_hz"][0].is_null());
  const std::string csv = s.read("a.csv");
  CHECK(csv.rfind("tau,adev_1,adev_2,adev_3\n0.01,", 0) == 0);
}

TEST_CASE("allan CLI: --rate, CSV, the NBS14 1000-point set on every tau", "[allan][cli]") {
  Scratch s;
  std::ostringstream text;
  std::uint64_t n = 1234567890;
  for (int i = 0; i < 1000; ++i) {
    text << std::setprecision(17) << static_cast<double>(n) / 2147483647.0 << "\n";
    n = 16807 * n % 2147483647;
  }
  s.write("nbs.csv", text.str());
  const Run r = s.allan("--in " + s.path("nbs.csv") + " --rate 1 --taus all --out-csv " + s.path("n.csv") +
                        " --out-json " + s.path("n.json"));
  INFO(r.err);
  REQUIRE(r.code == 0);
  std::istringstream csv(s.read("n.csv"));
  std::string line;
  std::getline(csv, line);
  CHECK(line == "tau,adev_1");
  int rows = 0, references = 0;
  while (std::getline(csv, line)) {
    ++rows;
    const auto comma = line.find(',');
    const double tau = std::stod(line.substr(0, comma)), adev = std::stod(line.substr(comma + 1));
    if (tau == 10) CHECK(std::abs(adev - 0.09159953) < 0.5e-8);
    if (tau == 100) CHECK(std::abs(adev - 0.03241343) < 0.5e-8);
    references += tau == 10 || tau == 100;
  }
  CHECK(references == 2);
  CHECK(rows == 499);  // m = 1 .. floor((N - 1) / 2)
  // White noise alone: the terms its curve does not show are said to be not fitted, not "nan".
  INFO(r.out);
  CHECK(r.out.find("nan") == std::string::npos);
  CHECK(r.out.find("not fitted") != std::string::npos);
}

TEST_CASE("allan CLI: deg/s input is converted to SI", "[allan][cli]") {
  Scratch s;
  uwbfuse::fusion::sim::Rng rng(10);
  std::ostringstream text;
  const double density_deg = 0.05;  // deg/s/sqrt(Hz)
  for (int i = 0; i < 100000; ++i) text << density_deg * std::sqrt(50.0) * rng.normal() << ",0\n";
  s.write("d.csv", text.str());
  const Run r = s.allan("--in " + s.path("d.csv") + " --rate 50 --units deg --out-csv " + s.path("d_out.csv") +
                        " --out-json " + s.path("d.json"));
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto j = nlohmann::json::parse(s.read("d.json"));
  CHECK(j["input"]["units"] == "deg/s");
  CHECK(j["axes"][0]["si"]["angle_random_walk_rad_per_sqrt_s"].get<double>() ==
        Approx(density_deg * std::numbers::pi / 180).epsilon(0.1));
  CHECK(j["axes"][1]["si"]["angle_random_walk_rad_per_sqrt_s"].is_null());  // a constant axis: no noise
}

TEST_CASE("allan CLI: errors leave no output; non-uniform time warns", "[allan][cli]") {
  Scratch s;
  const std::string outs = " --out-csv " + s.path("x.csv") + " --out-json " + s.path("x.json");
  CHECK(s.allan("--in " + s.path("missing.txt") + outs).code == 1);
  s.write("wide.txt", "0 1 2 3 4\n1 1 2 3 4\n");
  const Run wide = s.allan("--in " + s.path("wide.txt") + outs);
  CHECK(wide.code == 1);
  CHECK(wide.err.find("5 columns") != std::string::npos);
  s.write("short.txt", "0 1\n1 2\n");
  CHECK(s.allan("--in " + s.path("short.txt") + outs).code == 1);
  CHECK(s.allan("--in " + s.path("short.txt") + " --taus weekly" + outs).code == 2);
  CHECK(s.allan("--in " + s.path("short.txt") + " --rate -3" + outs).code == 2);
  // A good input but an unwritable JSON path: the CSV, written first, must not be left behind.
  s.write("ok.txt", "0 1\n1 2\n2 4\n3 3\n4 5\n");
  CHECK(s.allan("--in " + s.path("ok.txt") + " --out-csv " + s.path("x.csv") + " --out-json " +
                s.path("no/such/dir/x.json")).code == 1);
  CHECK_FALSE(fs::exists(s.path("x.csv")));
  CHECK_FALSE(fs::exists(s.path("x.json")));
  CHECK_FALSE(fs::exists(s.path("x.csv.tmp")));

  std::ostringstream text;
  for (int i = 0; i < 1000; ++i) text << (i < 500 ? i * 0.01 : i * 0.01 + 0.5) << ' ' << (i % 7) * 1e-3 << "\n";
  s.write("gap.txt", text.str());
  const Run gap = s.allan("--in " + s.path("gap.txt") + outs);
  CHECK(gap.code == 0);
  CHECK(gap.err.find("warning: 1 of 999 time steps") != std::string::npos);
}

TEST_CASE("allan CLI: --help prints allan's own options", "[allan][cli]") {
  Scratch s;
  const Run r = s.allan("--help");
  INFO(r.out);
  CHECK(r.code == 0);
  CHECK(r.out.rfind("usage: uwbfuse allan [OPTIONS]", 0) == 0);
  CHECK(r.out.find("--taus octave|decade|all") != std::string::npos);
  CHECK(r.out.find("--listen") == std::string::npos);  // not serve's
  CHECK(r.out.find("uwbfuse --help") != std::string::npos);
}
