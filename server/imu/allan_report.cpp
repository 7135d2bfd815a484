#include "server/imu/allan_report.h"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "fusion/allan/noise_terms.h"

namespace uwbfuse::imu {
namespace {

namespace allan = fusion::allan;
using nlohmann::json;

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json vec_json(const fusion::Vec3& v) {
  return json::array({number_or_null(v[0]), number_or_null(v[1]), number_or_null(v[2])});
}

json region_json(const allan::FitRegion& r) {
  if (!r.found) return nullptr;
  return {{"tau_lo_s", r.tau_lo}, {"tau_hi_s", r.tau_hi}, {"points", r.points}};
}

struct SensorUnits {
  const char* keys[5];
};
constexpr SensorUnits kGyroKeys{{"quantization_rad", "angle_random_walk_rad_per_sqrt_s", "bias_instability_rad_per_s",
                                 "rate_random_walk_rad_per_s_per_sqrt_s", "rate_ramp_rad_per_s2"}};
constexpr SensorUnits kAccelKeys{{"quantization_m_per_s", "velocity_random_walk_m_per_s_per_sqrt_s",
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

}  // namespace

AllanOutput analyse_allan(RateTable&& table, const AllanSettings& s, const std::function<void(double)>& progress,
                          const std::function<void(const std::string&)>& warn) {
  AllanOutput out;
  const std::size_t n = table.rates[0].size();
  out.samples = n;
  out.rate_hz = s.rate_hz ? *s.rate_hz : rate_from_time(table.time, warn);
  if (allan::max_cluster_size(n, allan::Overlap::Overlapping) == 0)
    throw std::runtime_error(s.input_name + ": " + std::to_string(n) + " samples; need at least 3");
  if (s.grid == allan::TauGrid::All && n > kMaxSamplesAllGrid)
    throw std::runtime_error("the `all` tau grid costs N^2/4 steps (" + fmt(static_cast<double>(n) * n / 4) + " for " +
                             std::to_string(n) + " samples); it is limited to " + std::to_string(kMaxSamplesAllGrid) +
                             " samples: use the decade grid");

  const double to_si = s.deg ? std::numbers::pi / 180.0 : 1.0;
  const SensorUnits& keys = s.gyro ? kGyroKeys : kAccelKeys;
  const std::size_t axes = table.rates.size();
  out.axes = axes;
  const auto ms = allan::cluster_sizes(n, s.grid, allan::Overlap::Overlapping);

  std::vector<allan::AllanCurve> curves;
  json axes_json = json::array();
  for (std::size_t a = 0; a < axes; ++a) {
    const auto axis_progress = [&](double f) {
      if (progress) progress((static_cast<double>(a) + f) / static_cast<double>(axes));
    };
    curves.push_back(allan::allan_deviation(table.rates[a], out.rate_hz, ms, allan::Overlap::Overlapping, axis_progress));
    std::vector<double>().swap(table.rates[a]);  // the curve is all that is needed from here on
    const allan::NoiseFit fit = allan::fit_noise_terms(curves.back());
    out.si_terms[a] = allan::scaled(fit.terms, to_si);
    json axis = {{"axis", a + 1},
                 {"si", terms_json(out.si_terms[a], keys)},
                 {"regions", {{"quantization", region_json(fit.quantization)},
                              {"angle_random_walk", region_json(fit.angle_random_walk)},
                              {"bias_instability", region_json(fit.bias_instability)},
                              {"rate_random_walk", region_json(fit.rate_random_walk)},
                              {"rate_ramp", region_json(fit.rate_ramp)}}}};
    if (s.gyro) axis["paper"] = paper_json(allan::to_paper_units(out.si_terms[a]));
    axes_json.push_back(std::move(axis));
  }

  allan::ImuNoise noise;
  if (s.gyro) allan::set_gyro(noise, out.si_terms);
  else allan::set_accel(noise, out.si_terms);

  out.csv = "tau";
  for (std::size_t a = 0; a < axes; ++a) {
    out.csv += ",adev_";  // appended piecewise: GCC 12 warns (-Wrestrict, falsely) on "," + string
    out.csv += std::to_string(a + 1);
  }
  out.csv += "\n";
  for (std::size_t i = 0; i < curves[0].points.size(); ++i) {
    out.csv += fmt(curves[0].points[i].tau);
    for (const auto& c : curves) {
      out.csv += ',';
      out.csv += fmt(c.points[i].adev);
    }
    out.csv += "\n";
  }

  const std::string input_units = s.gyro ? (s.deg ? "deg/s" : "rad/s") : "m/s^2";
  out.doc = {
      {"format", "uwbfuse-allan/1"},
      {"input",
       {{"file", s.input_name},
        {"sensor", s.gyro ? "gyro" : "accel"},
        {"units", input_units},
        {"samples", n},
        {"sample_rate_hz", out.rate_hz},
        {"duration_s", static_cast<double>(n) / out.rate_hz},
        {"rate_from", s.rate_hz ? s.rate_label : std::string("median time step")},
        {"axes", axes},
        {"lines", table.lines},
        {"bad_lines", table.bad_lines}}},
      {"curve", {{"estimator", "overlapping"}, {"tau_grid", allan::to_string(s.grid)}, {"points", ms.size()},
                 {"csv", s.csv_name.empty() ? json(nullptr) : json(s.csv_name)},
                 {"csv_units", {{"tau", "s"}, {"adev", input_units}}}}},
      {"axes", axes_json},
      {"noise", noise_json(noise)}};
  return out;
}

}  // namespace uwbfuse::imu
