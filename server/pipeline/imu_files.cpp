#include "server/pipeline/imu_files.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "server/cli/calibrate_imu_text.h"
#include "server/pipeline/live_config.h"

namespace uwbfuse::pipeline {

namespace {

using nlohmann::json;
namespace cal = fusion::calibration;

// Files read here are small (21 numbers, a JSON of a few kB): anything larger is not one of them.
constexpr std::uintmax_t kMaxFileBytes = 1 << 20;

std::string read_small_file(const std::string& path, const char* what, const char* option) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw ConfigError("cannot read the " + std::string(what) + " " + path + ": " + ec.message() + " (check " + option + ")");
  if (size > kMaxFileBytes)
    throw ConfigError(path + ": " + std::to_string(size) + " bytes is too large for a " + what + " (at most 1 MiB)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError("cannot read the " + std::string(what) + " " + path + " (check " + option + ")");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

void check_calibration_units(const cal::TriadCalibration& c, ImuTriad triad, const std::string& origin) {
  const bool acc = triad == ImuTriad::Accelerometer;
  const char* unit = acc ? "m/s^2" : "rad/s";
  const std::string redo = std::string("the server's ") + (acc ? "accelerometer" : "gyroscope") +
                           " samples are in " + unit +
                           ": run `uwbfuse calibrate-imu` on samples in SI units (m/s^2 and rad/s, as the "
                           "parsers give them), not raw counts";
  for (int i = 0; i < 3; ++i) {
    const std::string ix = std::to_string(i);
    const double k = c.K(i, i);
    if (!(k >= kMinScale && k <= kMaxScale))
      throw ConfigError(origin + ": K[" + ix + "][" + ix + "] = " + fmt(k) + " is not a scale near 1 (accepted " +
                        fmt(kMinScale) + " to " + fmt(kMaxScale) + "); " + redo);
    const double t = c.T(i, i);
    if (!(std::abs(t - 1.0) < 0.5))
      throw ConfigError(origin + ": T[" + ix + "][" + ix + "] = " + fmt(t) +
                        " is not a misalignment matrix (its diagonal is 1); check the file is a .calib of calibrate-imu");
    for (int j = 0; j < 3; ++j)
      if (i != j && !(std::abs(c.T(i, j)) < 0.5))
        throw ConfigError(origin + ": T[" + ix + "][" + std::to_string(j) + "] = " + fmt(c.T(i, j)) +
                          " is a misalignment above 30 degrees; check the file is a .calib of calibrate-imu");
    const double max_bias = acc ? kMaxAccBias : kMaxGyroBias;
    if (!(std::abs(c.B(i)) <= max_bias))
      throw ConfigError(origin + ": B[" + ix + "] = " + fmt(c.B(i)) + " is not a bias in " + unit + " (at most " +
                        fmt(max_bias) + " " + unit + "); " + redo);
  }
}

cal::TriadCalibration parse_triad_calibration(const std::string& text, ImuTriad triad, const std::string& origin) {
  std::string error;
  const auto c = cli::calib_text::parse_calib(text, &error);
  if (!c) throw ConfigError(origin + ": " + error + "; a .calib file as `uwbfuse calibrate-imu` writes it is expected");
  check_calibration_units(*c, triad, origin);
  return *c;
}

cal::ImuCalibration load_calibration_files(const std::string& acc_path, const std::string& gyro_path) {
  cal::ImuCalibration c;
  c.acc = parse_triad_calibration(read_small_file(acc_path, "accelerometer calibration", "--calib-dir / acc_calib"),
                                  ImuTriad::Accelerometer, acc_path);
  c.gyro = parse_triad_calibration(read_small_file(gyro_path, "gyroscope calibration", "--calib-dir / gyro_calib"),
                                   ImuTriad::Gyroscope, gyro_path);
  return c;
}

cal::ImuCalibration load_calibration_dir(const std::string& dir) {
  const std::filesystem::path d(dir);
  return load_calibration_files((d / "acc.calib").string(), (d / "gyro.calib").string());
}

fusion::allan::ImuNoise parse_noise_document(const json& doc, const std::string& origin) {
  const std::string pre = origin.empty() ? "" : origin + ": ";
  if (!doc.is_object()) throw ConfigError(pre + "expected a JSON object (the output of `uwbfuse allan --out-json`)");
  const json* noise = &doc;
  std::string path;
  if (doc.contains("noise")) {
    noise = &doc.at("noise");
    path = "noise.";
    if (!noise->is_object()) throw ConfigError(pre + "noise: expected an object, got " + std::string(noise->type_name()));
  }
  const auto format = noise->find("format");
  if (format == noise->end() || !format->is_string() || *format != "uwbfuse-imu-noise/1")
    throw ConfigError(pre + path + "format: expected \"uwbfuse-imu-noise/1\" (write the file with `uwbfuse allan --out-json`)");
  struct Field {
    const char* key;
    fusion::Vec3 fusion::allan::ImuNoise::*member;
    double max;
    const char* unit;
  };
  static const Field kFields[] = {
      {"gyro_white_rad_per_s_per_sqrt_hz", &fusion::allan::ImuNoise::gyro_white, kMaxGyroWhite, "rad/s/sqrt(Hz)"},
      {"gyro_bias_rw_rad_per_s2_per_sqrt_hz", &fusion::allan::ImuNoise::gyro_bias_rw, kMaxGyroBiasRw, "rad/s^2/sqrt(Hz)"},
      {"accel_white_m_per_s2_per_sqrt_hz", &fusion::allan::ImuNoise::accel_white, kMaxAccelWhite, "m/s^2/sqrt(Hz)"},
      {"accel_bias_rw_m_per_s3_per_sqrt_hz", &fusion::allan::ImuNoise::accel_bias_rw, kMaxAccelBiasRw, "m/s^3/sqrt(Hz)"},
  };
  fusion::allan::ImuNoise n;
  int given = 0;
  for (const auto& [key, value] : noise->items()) {
    if (key == "format") continue;
    const Field* f = nullptr;
    for (const auto& k : kFields)
      if (key == k.key) f = &k;
    if (!f) {
      std::string list;
      for (const auto& k : kFields) list += (list.empty() ? "" : ", ") + std::string(k.key);
      throw ConfigError(pre + path + key + ": unknown field (accepted: format, " + list + ")");
    }
    const std::string field = pre + path + key;
    if (!value.is_array() || value.size() != 3)
      throw ConfigError(field + ": expected [x, y, z] (numbers in " + f->unit + ", or null for an axis not measured)");
    for (int i = 0; i < 3; ++i) {
      const json& v = value[static_cast<std::size_t>(i)];
      if (v.is_null()) continue;
      if (!v.is_number()) throw ConfigError(field + "[" + std::to_string(i) + "]: expected a number or null, got " + v.dump());
      const double d = v.get<double>();
      if (!std::isfinite(d) || d <= 0 || d > f->max)
        throw ConfigError(field + "[" + std::to_string(i) + "] = " + v.dump() + " " + f->unit + " is not a plausible density (0 to " +
                          fmt(f->max) + "); the file must hold SI densities as `uwbfuse allan --out-json` writes them");
      (n.*(f->member))[i] = d;
      ++given;
    }
  }
  if (given == 0) throw ConfigError(pre + path + "no noise density is given (every term is null or absent)");
  return n;
}

fusion::allan::ImuNoise load_noise_file(const std::string& path) {
  const std::string text = read_small_file(path, "noise file", "--noise / \"noise\"");
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    throw ConfigError(path + ": not valid JSON: " + e.what());
  }
  return parse_noise_document(doc, path);
}

std::vector<std::string> split_file_list(const std::string& text, const std::string& option) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (item.empty()) throw ConfigError(option + ": expected FILE[,FILE] (the JSON of `uwbfuse allan --out-json`), got '" + text + "'");
    out.push_back(std::move(item));
    if (comma == std::string::npos) return out;
    start = comma + 1;
  }
}

fusion::TagConfig engine_config_with_noise(const std::vector<std::string>& noise_files, fusion::TagConfig base) {
  for (const auto& path : noise_files) base.imu.noise = fusion::allan::merged_into(load_noise_file(path), base.imu.noise);
  return base;
}

}  // namespace uwbfuse::pipeline
