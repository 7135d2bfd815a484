// `uwbfuse calibrate-imu`: the multi-position IMU calibration (fusion/calibration/multi_position.h)
// on two text files of raw samples; writes imu_tk-style acc.calib and gyro.calib plus a JSON report.
// See docs/imu-calibration.md.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "fusion/calibration/multi_position.h"
#include "server/cli/args.h"
#include "server/cli/calibrate_imu_text.h"
#include "server/cli/commands.h"
#include "server/imu/calibration_report.h"

namespace uwbfuse::cli {
namespace {

namespace cal = fusion::calibration;

constexpr int kMaxReportedErrors = 20;
constexpr std::size_t kChunkBytes = 1 << 20;

cal::TriadSeries read_series(const std::string& path, const char* option) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path + ": check the path (--" + option + ")");
  cal::TriadSeries series;
  calib_text::RowCounters counters;
  auto report = [&](const calib_text::RowError& e) {
    if (counters.skipped <= kMaxReportedErrors)
      std::fprintf(stderr, "calibrate-imu: %s line %llu: %s (line skipped)\n", path.c_str(),
                   static_cast<unsigned long long>(e.line), e.message.c_str());
  };
  // Whole lines go to the parser; the partial last line of a chunk waits for the next one.
  std::string carry;
  std::string chunk(kChunkBytes, '\0');
  while (in) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    const auto n = static_cast<std::size_t>(in.gcount());
    if (n == 0) break;
    carry.append(chunk.data(), n);
    const auto last_nl = carry.rfind('\n');
    if (last_nl == std::string::npos) {
      if (carry.size() > kChunkBytes)
        throw std::runtime_error(path + ": a line longer than 1 MiB: not a text file of samples?");
      continue;
    }
    calib_text::parse_rows(std::string_view(carry).substr(0, last_nl + 1), series, counters, report);
    carry.erase(0, last_nl + 1);
  }
  if (in.bad()) throw std::runtime_error("reading " + path + " failed: " + std::strerror(errno));
  if (!carry.empty()) calib_text::parse_rows(carry, series, counters, report);
  if (counters.skipped > kMaxReportedErrors)
    std::fprintf(stderr, "calibrate-imu: %s: %llu more malformed lines not shown\n", path.c_str(),
                 static_cast<unsigned long long>(counters.skipped - kMaxReportedErrors));
  std::fprintf(stderr, "calibrate-imu: %s: %llu lines, %llu samples, %llu skipped, %llu blank/comment\n", path.c_str(),
               static_cast<unsigned long long>(counters.lines), static_cast<unsigned long long>(counters.rows),
               static_cast<unsigned long long>(counters.skipped), static_cast<unsigned long long>(counters.blank));
  if (series.size() < 2) throw std::runtime_error(path + ": fewer than 2 valid samples (rows `t x y z`)");
  return series;
}

void write_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("cannot write " + path.string() + ": check the folder is writable (--out-dir)");
  out << text;
  out.close();
  if (!out) throw std::runtime_error("writing " + path.string() + " failed (disk full?)");
}

}  // namespace

int run_calibrate_imu(std::vector<std::string> argv) {
  Args args(std::move(argv));
  const std::string acc_path = args.take_required("acc");
  const std::string gyro_path = args.take_required("gyro");
  const std::filesystem::path out_dir = args.take_required("out-dir");
  cal::MultiPositionConfig cfg;
  cfg.g = args.take_double("g", 9.81, imu::kMinG, imu::kMaxG);
  cfg.init_static_s = args.take_double("init-static", 50.0, imu::kMinInitStatic, imu::kMaxInitStatic);
  cfg.min_interval_samples = static_cast<int>(args.take_uint("min-interval-samples", 100));
  cfg.acc_use_means = args.take_flag("acc-use-means");
  const std::string select = args.take_or("select", "rms");
  args.finish();
  if (select == "rms") cfg.selection = cal::KSelection::MinRms;
  else if (select == "cost") cfg.selection = cal::KSelection::MinTotalCost;
  else throw UsageError("--select: expected 'rms' or 'cost', got '" + select + "'");
  if (cfg.min_interval_samples < imu::kMinIntervalSamples || cfg.min_interval_samples > imu::kMaxIntervalSamples)
    throw UsageError("--min-interval-samples: expected " + std::to_string(imu::kMinIntervalSamples) + " to " +
                     std::to_string(imu::kMaxIntervalSamples));

  const auto acc = read_series(acc_path, "acc");
  const auto gyro = read_series(gyro_path, "gyro");
  const auto res = cal::calibrate_multi_position(acc, gyro, cfg, [](const std::string& line) {
    std::fprintf(stderr, "calibrate-imu: %s\n", line.c_str());
  });

  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw std::runtime_error("cannot create " + out_dir.string() + ": " + ec.message() + " (--out-dir)");
  write_file(out_dir / "acc.calib", calib_text::format_calib(res.calib.acc));
  write_file(out_dir / "gyro.calib", calib_text::format_calib(res.calib.gyro));

  const auto report = imu::calibration_report(res, cfg, {acc_path, gyro_path, acc.size(), gyro.size(), select});
  write_file(out_dir / "calibration.json", report.dump(2) + "\n");

  std::printf("calibrate-imu: k = %d, %zu static intervals, %d rotations\n", res.chosen_k, res.intervals.size(),
              res.gyro.motions);
  std::printf("accelerometer: RMS |a| - g = %.5f m/s^2\n%s", res.acc.rms, calib_text::format_calib(res.calib.acc).c_str());
  std::printf("gyroscope: RMS gravity-direction error = %.4f deg\n%s", res.gyro.rms_angle * 180.0 / M_PI,
              calib_text::format_calib(res.calib.gyro).c_str());
  std::printf("wrote %s, %s, %s\n", (out_dir / "acc.calib").c_str(), (out_dir / "gyro.calib").c_str(),
              (out_dir / "calibration.json").c_str());
  return 0;
}

}  // namespace uwbfuse::cli
