#include "server/imu/calibration_report.h"

#include <cmath>

namespace uwbfuse::imu {
namespace {

namespace cal = fusion::calibration;
using nlohmann::ordered_json;

ordered_json matrix_json(const fusion::Mat3& m) {
  ordered_json rows = ordered_json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({m(r, 0) + 0.0, m(r, 1) + 0.0, m(r, 2) + 0.0});  // no -0
  return rows;
}

ordered_json vector_json(const fusion::Vec3& v) { return {v(0), v(1), v(2)}; }

ordered_json triad_json(const cal::TriadCalibration& c, const char* si_unit) {
  return {{"T", matrix_json(c.T)},
          {"K", matrix_json(c.K)},
          {"B", vector_json(c.B)},
          {"units", {{"T", "dimensionless"}, {"K", std::string(si_unit) + " per input unit"}, {"B", "input units"}}}};
}

}  // namespace

ordered_json calibration_report(const cal::MultiPositionResult& res, const cal::MultiPositionConfig& cfg,
                                const CalibrationInputs& in) {
  ordered_json intervals = ordered_json::array();
  for (const auto& iv : res.intervals)
    intervals.push_back({{"start_s", iv.t_start}, {"end_s", iv.t_end}, {"samples", iv.samples()}});
  ordered_json candidates = ordered_json::array();
  for (const auto& c : res.candidates)
    candidates.push_back({{"k", c.k},
                          {"threshold_raw2", c.threshold},
                          {"intervals_detected", c.intervals_detected},
                          {"intervals_used", c.intervals_used},
                          {"fitted", c.fitted},
                          {"start", c.fitted ? (c.ellipsoid_start ? "ellipsoid" : "bounding-box") : "none"},
                          {"cost_m2_s4", c.cost},
                          {"rms_m_s2", c.rms},
                          {"iterations", c.iterations},
                          {"converged", c.converged}});
  return {
      {"method", "multi-position calibration, Tedaldi, Pretto, Menegatti, ICRA 2014 (imu_tk model X' = T*K*(X - B))"},
      {"inputs", {{"acc", in.acc_name}, {"gyro", in.gyro_name}, {"acc_samples", in.acc_samples},
                  {"gyro_samples", in.gyro_samples}}},
      {"settings", {{"g_m_s2", cfg.g},
                    {"init_static_s", cfg.init_static_s},
                    {"window_samples", cfg.window},
                    {"min_interval_samples", cfg.min_interval_samples},
                    {"min_intervals", cfg.min_intervals},
                    {"k_range", {cfg.k_min, cfg.k_max}},
                    {"acc_use_means", cfg.acc_use_means},
                    {"select", in.select}}},
      {"acc", triad_json(res.calib.acc, "m/s^2")},
      {"gyro", triad_json(res.calib.gyro, "rad/s")},
      {"initial_guess", {{"acc", triad_json(res.acc_initial, "m/s^2")},
                         {"acc_from", res.acc_initial_from_ellipsoid ? "ellipsoid fit" : "bounding box"},
                         {"gyro", triad_json(res.gyro_initial, "rad/s")}}},
      {"residuals", {{"acc_rms_m_s2", res.acc.rms},
                     {"acc_cost_m2_s4", res.acc.lm.final_cost},
                     {"acc_residual_count", res.acc.residuals},
                     {"gyro_rms_unit_chord", res.gyro.rms},
                     {"gyro_cost_unit_chord2", res.gyro.lm.final_cost},
                     {"gyro_rms_angle_deg", res.gyro.rms_angle * 180.0 / M_PI},
                     {"gyro_max_angle_deg", res.gyro.max_angle * 180.0 / M_PI},
                     {"gyro_rotations", res.gyro.motions}}},
      {"iterations", {{"acc", res.acc.lm.iterations},
                      {"acc_stop", cal::to_string(res.acc.lm.stop)},
                      {"gyro", res.gyro.lm.iterations},
                      {"gyro_stop", cal::to_string(res.gyro.lm.stop)}}},
      {"detector", {{"init_samples_acc", res.init_samples_acc},
                    {"init_samples_gyro", res.init_samples_gyro},
                    {"init_acc_variance_raw2", vector_json(res.init_acc_variance)},
                    {"chosen_k", res.chosen_k},
                    {"threshold_raw2", res.threshold},
                    {"candidates", candidates}}},
      {"static_intervals", intervals},
  };
}

}  // namespace uwbfuse::imu
