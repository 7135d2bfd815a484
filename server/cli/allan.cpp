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

namespace uwbfuse::cli {

namespace {

namespace allan = fusion::allan;
using nlohmann::json;

// Bounds: 50 M rows is 5.8 days at 100 Hz (1.2 GB of doubles for 3 axes); the `all` grid costs
// N^2/4 second differences, so it is refused above 200 000 samples (1e10 steps, minutes).
constexpr std::size_t kMaxSamples = 50'000'000;
constexpr std::size_t kMaxSamplesAllGrid = 200'000;
constexpr int kMaxReportedErrors = 20;
constexpr std::uintmax_t kProgressBytes = 64u << 20;

struct Table {
  std::vector<double> time;                 // s, when the file has a time column
  std::vector<std::vector<double>> rates;   // one vector per axis
  std::uint64_t bad_lines = 0;
  std::uint64_t lines = 0;
  bool header_skipped = false;
};

// Fields separated by whitespace and/or one comma. Returns false if any field is not a finite number.
bool parse_fields(std::string_view s, std::vector<double>& out) {
  out.clear();
  std::size_t i = 0;
  while (true) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
    if (i == s.size()) return true;
    double v = 0;
    const char* begin = s.data() + i;
    if (*begin == '+') ++begin;  // from_chars refuses a leading '+'
    auto [end, ec] = std::from_chars(begin, s.data() + s.size(), v);
    if (ec != std::errc() || !std::isfinite(v)) return false;
    out.push_back(v);
    i = static_cast<std::size_t>(end - s.data());
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
    if (i < s.size() && s[i] == ',') {
      ++i;
      while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
      if (i == s.size()) return false;  // trailing comma: an empty field
    } else if (i < s.size() && end == s.data() + i) {
      return false;  // two things glued together, e.g. "1.5x"
    }
  }
}

bool looks_like_header(std::string_view s) {
  return std::any_of(s.begin(), s.end(), [](char c) { return std::isalpha(static_cast<unsigned char>(c)) && c != 'e' && c != 'E'; });
}

Table read_table(const std::string& path, bool has_time) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path + ": check the path (--in)");
  std::error_code size_error;
  const auto total_bytes = std::filesystem::file_size(path, size_error);
  const bool show_progress = !size_error && total_bytes > kProgressBytes;
  int next_decile = 1;
  std::uintmax_t done_bytes = 0;

  Table t;
  std::size_t columns = 0;
  std::string line;
  std::vector<double> fields;
  auto bad = [&](const std::string& why) {
    if (t.bad_lines++ < kMaxReportedErrors)
      std::fprintf(stderr, "allan: %s line %llu: %s (line skipped)\n", path.c_str(),
                   static_cast<unsigned long long>(t.lines), why.c_str());
  };
  while (std::getline(in, line)) {
    ++t.lines;
    done_bytes += line.size() + 1;
    if (show_progress && done_bytes * 10 >= next_decile * total_bytes) {
      std::fprintf(stderr, "allan: reading %d %% (%.1f of %.1f MB)\n", next_decile * 10, done_bytes / 1e6,
                   total_bytes / 1e6);
      ++next_decile;
    }
    std::string_view s(line);
    if (auto hash = s.find('#'); hash != std::string_view::npos) s = s.substr(0, hash);
    if (s.find_first_not_of(" \t\r") == std::string_view::npos) continue;
    if (!parse_fields(s, fields)) {
      if (columns == 0 && !t.header_skipped && looks_like_header(s)) {
        t.header_skipped = true;
        std::fprintf(stderr, "allan: %s line %llu taken as a header\n", path.c_str(),
                     static_cast<unsigned long long>(t.lines));
      } else {
        bad("expected numbers separated by spaces or commas");
      }
      continue;
    }
    if (columns == 0) {
      const std::size_t axes = fields.size() - (has_time ? 1 : 0);
      if (fields.size() < (has_time ? 2u : 1u) || axes > 3)
        throw std::runtime_error(path + " line " + std::to_string(t.lines) + ": " + std::to_string(fields.size()) +
                                 " columns; expected " +
                                 (has_time ? "time then 1 to 3 rates (or give --rate HZ for rate columns only)"
                                           : "1 to 3 rate columns (--rate given, so no time column)"));
      columns = fields.size();
      t.rates.resize(axes);
    }
    if (fields.size() != columns) {
      bad(std::to_string(fields.size()) + " columns where the first data row had " + std::to_string(columns));
      continue;
    }
    if (t.rates[0].size() >= kMaxSamples)
      throw std::runtime_error(path + ": more than " + std::to_string(kMaxSamples) +
                               " samples; split the recording (the limit bounds memory)");
    std::size_t k = 0;
    if (has_time) t.time.push_back(fields[k++]);
    for (auto& axis : t.rates) axis.push_back(fields[k++]);
  }
  if (in.bad()) throw std::runtime_error("reading " + path + " failed");
  if (t.rates.empty()) throw std::runtime_error(path + ": no data rows");
  return t;
}

// Sample rate from the median time step; warns when steps stray from it.
double rate_from_time(const std::vector<double>& time) {
  if (time.size() < 2) throw std::runtime_error("need at least two rows to derive the rate from the time column");
  std::vector<double> dt(time.size() - 1);
  for (std::size_t i = 0; i + 1 < time.size(); ++i) dt[i] = time[i + 1] - time[i];
  std::vector<double> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  if (!(median > 0))
    throw std::runtime_error("the time column does not increase (median step " + std::to_string(median) +
                             " s); give --rate HZ if the first column is not time");
  std::size_t off = 0, backwards = 0;
  double largest_gap = 0;
  for (double d : dt) {
    if (std::abs(d - median) > 0.1 * median) ++off;
    if (d <= 0) ++backwards;
    largest_gap = std::max(largest_gap, d);
  }
  if (off > 0)
    std::fprintf(stderr,
                 "allan: warning: %zu of %zu time steps (%.3f %%) differ from the median step %.6g s by more "
                 "than 10 %% (%zu not increasing, largest step %.6g s); Allan deviation assumes uniform "
                 "sampling, so gaps and jitter bias the long taus\n",
                 off, dt.size(), 100.0 * static_cast<double>(off) / static_cast<double>(dt.size()), median, backwards,
                 largest_gap);
  return 1.0 / median;
}

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json vec_json(const fusion::Vec3& v) { return json::array({number_or_null(v[0]), number_or_null(v[1]), number_or_null(v[2])}); }

json region_json(const allan::FitRegion& r) {
  if (!r.found) return nullptr;
  return {{"tau_lo_s", r.tau_lo}, {"tau_hi_s", r.tau_hi}, {"points", r.points}};
}

struct SensorUnits {
  const char* rate;  // the SI rate unit, for messages
  const char* keys[5];
};
constexpr SensorUnits kGyroKeys{"rad/s",
                                {"quantization_rad", "angle_random_walk_rad_per_sqrt_s", "bias_instability_rad_per_s",
                                 "rate_random_walk_rad_per_s_per_sqrt_s", "rate_ramp_rad_per_s2"}};
constexpr SensorUnits kAccelKeys{"m/s^2",
                                 {"quantization_m_per_s", "velocity_random_walk_m_per_s_per_sqrt_s",
                                  "bias_instability_m_per_s2", "accel_random_walk_m_per_s2_per_sqrt_s",
                                  "accel_ramp_m_per_s3"}};

json terms_json(const allan::AllanTerms& t, const SensorUnits& u) {
  return {{u.keys[0], number_or_null(t.quantization)},
          {u.keys[1], number_or_null(t.angle_random_walk)},
          {u.keys[2], number_or_null(t.bias_instability)},
          {u.keys[3], number_or_null(t.rate_random_walk)},
          {u.keys[4], number_or_null(t.rate_ramp)}};
}

json paper_json(const allan::PaperAllanTerms& p) {
  return {{"quantization_deg", number_or_null(p.quantization)},
          {"angle_random_walk_deg_per_sqrt_h", number_or_null(p.angle_random_walk)},
          {"bias_instability_deg_per_h", number_or_null(p.bias_instability)},
          {"rate_random_walk_deg_per_h_per_sqrt_h", number_or_null(p.rate_random_walk)},
          {"rate_ramp_deg_per_h2", number_or_null(p.rate_ramp)}};
}

json noise_json(const allan::ImuNoise& n) {
  return {{"format", "uwbfuse-imu-noise/1"},
          {"gyro_white_rad_per_s_per_sqrt_hz", vec_json(n.gyro_white)},
          {"gyro_bias_rw_rad_per_s2_per_sqrt_hz", vec_json(n.gyro_bias_rw)},
          {"accel_white_m_per_s2_per_sqrt_hz", vec_json(n.accel_white)},
          {"accel_bias_rw_m_per_s3_per_sqrt_hz", vec_json(n.accel_bias_rw)}};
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

  Table table = read_table(in_path, !rate_text);
  const std::size_t n = table.rates[0].size();
  if (!rate_text) rate_hz = rate_from_time(table.time);
  if (allan::max_cluster_size(n, allan::Overlap::Overlapping) == 0)
    throw std::runtime_error(in_path + ": " + std::to_string(n) + " samples; need at least 3");
  if (*grid == allan::TauGrid::All && n > kMaxSamplesAllGrid)
    throw UsageError("--taus all costs N^2/4 steps (" + fmt(static_cast<double>(n) * n / 4) + " for " +
                     std::to_string(n) + " samples); it is limited to " + std::to_string(kMaxSamplesAllGrid) +
                     " samples: use --taus decade");

  const bool gyro = sensor == "gyro";
  const double to_si = units == "deg" ? std::numbers::pi / 180.0 : 1.0;
  const SensorUnits& keys = gyro ? kGyroKeys : kAccelKeys;
  const std::size_t axes = table.rates.size();
  const auto ms = allan::cluster_sizes(n, *grid, allan::Overlap::Overlapping);
  const bool show_progress = static_cast<double>(n) * static_cast<double>(ms.size()) > 2e8;

  std::vector<allan::AllanCurve> curves;
  allan::AxisTerms si_terms;  // missing axes stay NaN
  json axes_json = json::array();
  for (std::size_t a = 0; a < axes; ++a) {
    curves.push_back(allan::allan_deviation(table.rates[a], rate_hz, ms, allan::Overlap::Overlapping));
    std::vector<double>().swap(table.rates[a]);  // the curve is all that is needed from here on
    const allan::NoiseFit fit = allan::fit_noise_terms(curves.back());
    si_terms[a] = allan::scaled(fit.terms, to_si);
    json axis = {{"axis", a + 1},
                 {"si", terms_json(si_terms[a], keys)},
                 {"regions", {{"quantization", region_json(fit.quantization)},
                              {"angle_random_walk", region_json(fit.angle_random_walk)},
                              {"bias_instability", region_json(fit.bias_instability)},
                              {"rate_random_walk", region_json(fit.rate_random_walk)},
                              {"rate_ramp", region_json(fit.rate_ramp)}}}};
    if (gyro) axis["paper"] = paper_json(allan::to_paper_units(si_terms[a]));
    axes_json.push_back(std::move(axis));
    if (show_progress) std::fprintf(stderr, "allan: axis %zu of %zu done\n", a + 1, axes);
  }

  allan::ImuNoise noise;
  if (gyro) allan::set_gyro(noise, si_terms);
  else allan::set_accel(noise, si_terms);

  std::string csv = "tau";
  for (std::size_t a = 0; a < axes; ++a) {
    csv += ",adev_";  // appended piecewise: GCC 12 warns (-Wrestrict, falsely) on "," + string
    csv += std::to_string(a + 1);
  }
  csv += "\n";
  for (std::size_t i = 0; i < curves[0].points.size(); ++i) {
    csv += fmt(curves[0].points[i].tau);
    for (const auto& c : curves) {
      csv += ',';
      csv += fmt(c.points[i].adev);
    }
    csv += "\n";
  }

  const std::string input_units = gyro ? (units == "deg" ? "deg/s" : "rad/s") : "m/s^2";
  const json doc = {
      {"format", "uwbfuse-allan/1"},
      {"input",
       {{"file", in_path},
        {"sensor", sensor},
        {"units", input_units},
        {"samples", n},
        {"sample_rate_hz", rate_hz},
        {"duration_s", static_cast<double>(n) / rate_hz},
        {"rate_from", rate_text ? "--rate" : "median time step"},
        {"axes", axes},
        {"lines", table.lines},
        {"bad_lines", table.bad_lines}}},
      {"curve", {{"estimator", "overlapping"}, {"tau_grid", allan::to_string(*grid)}, {"points", ms.size()},
                 {"csv", csv_path}, {"csv_units", {{"tau", "s"}, {"adev", input_units}}}}},
      {"axes", axes_json},
      {"noise", noise_json(noise)}};
  write_all_or_nothing({{csv_path, csv}, {json_path, doc.dump(2) + "\n"}});

  std::printf("allan: %zu samples x %zu axes at %.6g Hz (%.1f s), %zu taus, %llu bad lines -> %s, %s\n", n, axes,
              rate_hz, static_cast<double>(n) / rate_hz, curves[0].points.size(),
              static_cast<unsigned long long>(table.bad_lines), csv_path.c_str(), json_path.c_str());
  // A term the curve does not show (too short a record for its slope) is said so, not printed as nan.
  auto term = [](const char* name, double v, const char* unit) {
    char b[64];
    if (std::isfinite(v)) std::snprintf(b, sizeof b, "%s %.3g %s", name, v, unit);
    else std::snprintf(b, sizeof b, "%s not fitted", name);
    return std::string(b);
  };
  for (std::size_t a = 0; a < axes; ++a) {
    const auto& t = si_terms[a];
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
  if (table.bad_lines > 0)
    std::printf("allan: %llu bad lines skipped (the first %d are listed above)\n",
                static_cast<unsigned long long>(table.bad_lines), kMaxReportedErrors);
  return 0;
}

}  // namespace uwbfuse::cli
