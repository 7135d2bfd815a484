// `uwbfuse allan`: Allan deviation of recorded rate data and its IEEE 952 noise terms
// (docs/allan.md). Reads a whole text file of 1 to 3 rate columns (optionally after a time
// column), writes the overlapping ADEV curve as CSV and the fitted terms plus the EKF noise model
// as JSON. Both outputs are written to temporary files and renamed only when everything worked.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

#include "fusion/allan/allan_deviation.h"
#include "fusion/allan/noise_fit.h"
#include "fusion/allan/noise_model.h"
#include "server/cli/args.h"
#include "server/cli/commands.h"
#include "server/imu/allan_report.h"
#include "server/imu/rate_table.h"

namespace uwbfuse::cli {

namespace {

namespace allan = fusion::allan;
using nlohmann::json;

constexpr int kMaxReportedErrors = 20;
constexpr std::uintmax_t kProgressBytes = 64u << 20;

// The shared reader (server/imu/rate_table.h) fed line by line, with the CLI's messages: the first
// malformed lines on stderr, and progress by deciles for large files.
imu::RateTable read_table(const std::string& path, bool has_time) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path + ": check the path (--in)");
  std::error_code size_error;
  const auto total_bytes = std::filesystem::file_size(path, size_error);
  const bool show_progress = !size_error && total_bytes > kProgressBytes;
  int next_decile = 1;
  std::uintmax_t done_bytes = 0;
  std::uint64_t reported = 0;
  imu::RateTableReader reader(
      path, has_time,
      [&](std::uint64_t line, const std::string& why) {
        if (reported++ < kMaxReportedErrors)
          std::fprintf(stderr, "allan: %s line %llu: %s (line skipped)\n", path.c_str(),
                       static_cast<unsigned long long>(line), why.c_str());
      },
      [&](std::uint64_t line, const std::string&) {
        std::fprintf(stderr, "allan: %s line %llu taken as a header\n", path.c_str(), static_cast<unsigned long long>(line));
      });
  std::string line;
  while (std::getline(in, line)) {
    done_bytes += line.size() + 1;
    if (show_progress && done_bytes * 10 >= next_decile * total_bytes) {
      std::fprintf(stderr, "allan: reading %d %% (%.1f of %.1f MB)\n", next_decile * 10, done_bytes / 1e6,
                   total_bytes / 1e6);
      ++next_decile;
    }
    reader.add_line(line);
  }
  if (in.bad()) throw std::runtime_error("reading " + path + " failed");
  return std::move(reader).finish();
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

// Writes every file to PATH.tmp first, then renames them all; on any failure removes the
// temporaries, so an error leaves no partial output.
void write_all_or_nothing(const std::vector<std::pair<std::string, std::string>>& files) {
  std::vector<std::string> temps;
  try {
    for (const auto& [path, text] : files) {
      const std::string tmp = path + ".tmp";
      temps.push_back(tmp);
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out) throw std::runtime_error("cannot write " + path + ": check the folder exists and is writable");
      out.write(text.data(), static_cast<std::streamsize>(text.size()));
      out.close();
      if (!out) throw std::runtime_error("writing " + path + " failed (disk full?)");
    }
    for (std::size_t i = 0; i < files.size(); ++i) std::filesystem::rename(temps[i], files[i].first);
  } catch (...) {
    std::error_code ignored;
    for (const auto& tmp : temps) std::filesystem::remove(tmp, ignored);
    throw;
  }
}

}  // namespace

int run_allan(std::vector<std::string> argv) {
  Args args(std::move(argv));
  const std::string in_path = args.take_required("in");
  const std::optional<std::string> rate_text = args.take("rate");
  const std::string grid_name = args.take_or("taus", "octave");
  const std::string csv_path = args.take_required("out-csv");
  const std::string json_path = args.take_required("out-json");
  const std::string units = args.take_or("units", "rad");
  const std::string sensor = args.take_or("sensor", "gyro");
  args.finish();

  const auto grid = allan::parse_tau_grid(grid_name);
  if (!grid) throw UsageError("--taus: expected octave, decade or all, got '" + grid_name + "'");
  if (units != "rad" && units != "deg") throw UsageError("--units: expected rad (rad/s input) or deg (deg/s input), got '" + units + "'");
  if (sensor != "gyro" && sensor != "accel") throw UsageError("--sensor: expected gyro or accel, got '" + sensor + "'");
  if (sensor == "accel" && units != "rad") throw UsageError("--units applies to gyro data; accelerometer input is m/s^2");
  double rate_hz = 0;
  if (rate_text) {
    auto [end, ec] = std::from_chars(rate_text->data(), rate_text->data() + rate_text->size(), rate_hz);
    if (ec != std::errc() || end != rate_text->data() + rate_text->size() || !(rate_hz > 0) || !std::isfinite(rate_hz))
      throw UsageError("--rate: expected a sample rate in Hz above 0, got '" + *rate_text + "'");
  }

  imu::AllanSettings settings;
  if (rate_text) settings.rate_hz = rate_hz;
  settings.grid = *grid;
  settings.deg = units == "deg";
  settings.gyro = sensor == "gyro";
  settings.input_name = in_path;
  settings.csv_name = csv_path;
  imu::RateTable table = read_table(in_path, !rate_text);
  const std::uint64_t bad_lines = table.bad_lines;
  if (*grid == allan::TauGrid::All && table.rates[0].size() > imu::kMaxSamplesAllGrid)
    throw UsageError("--taus all costs N^2/4 steps (" + fmt(static_cast<double>(table.rates[0].size()) * table.rates[0].size() / 4) +
                     " for " + std::to_string(table.rates[0].size()) + " samples); it is limited to " +
                     std::to_string(imu::kMaxSamplesAllGrid) + " samples: use --taus decade");
  const double work = static_cast<double>(table.rates[0].size()) * static_cast<double>(table.rates.size()) *
                      static_cast<double>(allan::cluster_sizes(table.rates[0].size(), *grid, allan::Overlap::Overlapping).size());
  int next_tenth = 1;
  const auto out = imu::analyse_allan(
      std::move(table), settings,
      [&](double f) {
        if (work > 2e8 && f * 10 >= next_tenth) std::fprintf(stderr, "allan: %d %% of the curves done\n", 10 * next_tenth++);
      },
      [](const std::string& w) { std::fprintf(stderr, "allan: warning: %s\n", w.c_str()); });
  const bool gyro = settings.gyro;
  const std::size_t n = out.samples, axes = out.axes;
  rate_hz = out.rate_hz;
  const std::string& csv = out.csv;
  const json& doc = out.doc;
  write_all_or_nothing({{csv_path, csv}, {json_path, doc.dump(2) + "\n"}});

  std::printf("allan: %zu samples x %zu axes at %.6g Hz (%.1f s), %zu taus, %llu bad lines -> %s, %s\n", n, axes,
              rate_hz, static_cast<double>(n) / rate_hz, doc["curve"]["points"].get<std::size_t>(),
              static_cast<unsigned long long>(bad_lines), csv_path.c_str(), json_path.c_str());
  // A term the curve does not show (too short a record for its slope) is said so, not printed as nan.
  auto term = [](const char* name, double v, const char* unit) {
    char b[64];
    if (std::isfinite(v)) std::snprintf(b, sizeof b, "%s %.3g %s", name, v, unit);
    else std::snprintf(b, sizeof b, "%s not fitted", name);
    return std::string(b);
  };
  for (std::size_t a = 0; a < axes; ++a) {
    const auto& t = out.si_terms[a];
    if (gyro) {
      const auto p = allan::to_paper_units(t);
      std::printf("allan: axis %zu: %s, %s, %s, %s, %s\n", a + 1, term("Q", p.quantization, "deg").c_str(),
                  term("N", p.angle_random_walk, "deg/sqrt(h)").c_str(), term("B", p.bias_instability, "deg/h").c_str(),
                  term("K", p.rate_random_walk, "deg/h/sqrt(h)").c_str(), term("R", p.rate_ramp, "deg/h^2").c_str());
    } else {
      std::printf("allan: axis %zu: %s, %s, %s, %s, %s\n", a + 1, term("Q", t.quantization, "m/s").c_str(),
                  term("N", t.angle_random_walk, "m/s/sqrt(s)").c_str(), term("B", t.bias_instability, "m/s^2").c_str(),
                  term("K", t.rate_random_walk, "m/s^2/sqrt(s)").c_str(), term("R", t.rate_ramp, "m/s^3").c_str());
    }
  }
  if (bad_lines > 0)
    std::printf("allan: %llu bad lines skipped (the first %d are listed above)\n",
                static_cast<unsigned long long>(bad_lines), kMaxReportedErrors);
  return 0;
}

}  // namespace uwbfuse::cli
