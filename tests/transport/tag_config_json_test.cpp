// The effective estimator configuration as `serve` logs and stores it and `replay` prints it
// (server/pipeline/tag_config_json.h): every field, units in the key names, NaN as null.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "server/pipeline/tag_config_json.h"

using nlohmann::json;
using uwbfuse::fusion::TagConfig;
using uwbfuse::pipeline::tag_config_json;

namespace {

// Calls f(path, value) for every leaf (numbers, booleans, strings, nulls; arrays as one leaf).
template <class F>
void for_each_leaf(const json& j, const std::string& path, F&& f) {
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) for_each_leaf(v, path.empty() ? k : path + "." + k, f);
    return;
  }
  f(path, j);
}

std::string last_key(const std::string& path) { return path.substr(path.rfind('.') + 1); }

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

TEST_CASE("the estimator configuration JSON: the defaults, with NaN as null") {
  const json j = tag_config_json(TagConfig{});
  CHECK(j["tag_height_m"].is_null());  // NaN: not set (docs/fusion.md)
  CHECK(j["anchor_plane_side"] == "floor");
  CHECK(j["floor_z_m"] == 0.0);
  CHECK(j["use_imu"] == true);
  CHECK(j["range_sigma_m"] == TagConfig{}.range_sigma);
  CHECK(j["imu"]["lever_arm_m"] == json::array({0.0, 0.0, 0.0}));
  CHECK(j["init_sigma_anchor_bias_m"] == TagConfig{}.init_sigma_anchor_bias);
  CHECK(j["track"]["model_sigma_m"] == TagConfig{}.track.model_sigma);
  CHECK(j["static_detector"]["gyro_mean_max_rad_per_s"] == TagConfig{}.static_detector.gyro_mean_max);
  CHECK(j["imu"]["noise"]["gyro_white_rad_per_s_per_sqrt_hz"].size() == 3);
  // One line when dumped compactly, and valid JSON (no NaN or Infinity tokens).
  const std::string line = j.dump();
  CHECK(line.find('\n') == std::string::npos);
  CHECK(json::parse(line) == j);
}

TEST_CASE("the estimator configuration JSON shows what was changed") {
  TagConfig c;
  c.tag_height = 1.0;
  c.anchor_plane_side = uwbfuse::fusion::PlaneSide::Above;
  c.floor_z = -2.5;
  c.use_imu = false;
  c.estimate_anchor_biases = true;
  c.imu.lever_arm = uwbfuse::fusion::Vec3(0.1, -0.2, 0.3);
  c.init_sigma_anchor_bias = 0.03;
  const json j = tag_config_json(c);
  CHECK(j["tag_height_m"] == 1.0);
  CHECK(j["anchor_plane_side"] == "above");
  CHECK(j["floor_z_m"] == -2.5);
  CHECK(j["use_imu"] == false);
  CHECK(j["estimate_anchor_biases"] == true);
  CHECK(j["imu"]["lever_arm_m"] == json::array({0.1, -0.2, 0.3}));
  CHECK(j["init_sigma_anchor_bias_m"] == 0.03);
  c.anchor_plane_side = uwbfuse::fusion::PlaneSide::Below;
  CHECK(tag_config_json(c)["anchor_plane_side"] == "below");
}

TEST_CASE("every number of the estimator configuration JSON says its unit") {
  // The suffixes docs/configuration.md lists; a key without one must be a count or a
  // dimensionless number, and is named here. A new field of TagConfig needs one or the other.
  const std::vector<std::string> units = {"_m", "_s", "_deg", "_rad", "_m_per_s", "_m_per_s2", "_rad_per_s",
                                          "_m_per_sqrt_s", "_m2_per_s3", "_m2_per_s", "_per_sqrt_hz", "_chi2", "_db"};
  // Counts (hypotheses, prune_epochs range epochs, every IMU samples, window and lost_run and
  // min_short ranges, max_iterations linearisations, imu_disagreement_epochs), normalised
  // residuals in standard deviations (*_sigmas, inconsistent_median, score_nis_cap), factors
  // and fractions.
  const std::set<std::string> unitless = {"hypotheses", "prune_epochs", "prune_score_margin", "score_nis_cap",
                                          "max_iterations", "every", "window", "lost_fraction", "lost_run",
                                          "inconsistent_median", "min_short", "huber_k_sigmas", "reject_nu_sigmas",
                                          "max_first_path_inflation", "imu_loss_margin", "imu_disagreement_epochs",
                                          "quality_max_hdop"};
  // The unit leads the name: dB of first-path gap per extra range sigma.
  const std::set<std::string> unit_in_name = {"db_per_sigma"};
  std::size_t numbers = 0;
  for_each_leaf(tag_config_json(TagConfig{}), "", [&](const std::string& path, const json& v) {
    const bool numeric = v.is_number() || (v.is_array() && !v.empty() && v[0].is_number()) || path == "tag_height_m";
    if (!numeric) return;
    ++numbers;
    const std::string key = last_key(path);
    bool has_unit = false;
    for (const auto& u : units) has_unit = has_unit || ends_with(key, u);
    INFO(path);
    CHECK((has_unit || unitless.count(key) == 1 || unit_in_name.count(key) == 1));
  });
  CHECK(numbers > 60);
}

TEST_CASE("every field of TagConfig reaches the estimator configuration JSON with its value") {
  // Every field set to a value of its own (no two alike, none a default), then every leaf of the
  // JSON compared with it: a field left out, written under another field's key or converted
  // wrongly fails here; a key the list below does not name fails too. The sizeof guard below
  // catches a field added to TagConfig without being added here.
  using uwbfuse::fusion::Vec3;
  TagConfig c;
  std::map<std::string, json> expected;
  double next = 1.0;
  const auto set = [&](double& field, const std::string& key) {
    field = next;
    next += 0.125;  // exact in binary: the JSON number is the very same double
    expected[key] = field;
  };
  const auto set_int = [&](int& field, const std::string& key) {
    field = static_cast<int>(next * 8);
    next += 0.125;
    expected[key] = field;
  };
  const auto set_vec = [&](Vec3& field, const std::string& key) {
    field = Vec3(next, next + 0.125, next + 0.25);
    next += 0.375;
    expected[key] = json::array({field.x(), field.y(), field.z()});
  };
  const auto set_flag = [&](bool& field, const std::string& key) {
    field = !field;  // every flag away from its default
    expected[key] = field;
  };

  set(c.tag_height, "tag_height_m");
  c.anchor_plane_side = uwbfuse::fusion::PlaneSide::Above;
  expected["anchor_plane_side"] = "above";
  set(c.floor_z, "floor_z_m");
  set_flag(c.use_imu, "use_imu");
  set(c.range_sigma, "range_sigma_m");
  set(c.range_sigma_per_m, "range_sigma_per_m");
  set(c.uwb_fix_range_sigma, "uwb_fix_range_sigma_m");
  set(c.robust.huber_k, "robust.huber_k_sigmas");
  set(c.robust.reject_nu, "robust.reject_nu_sigmas");
  set_flag(c.robust.use_first_path, "robust.use_first_path");
  set(c.robust.los_gap_db, "robust.los_gap_db");
  set(c.robust.db_per_sigma, "robust.db_per_sigma");
  set(c.robust.max_first_path_inflation, "robust.max_first_path_inflation");
  set_int(c.iterated.max_iterations, "iterated.max_iterations");
  set(c.iterated.iterate_above_m, "iterated.iterate_above_m");
  set_flag(c.estimate_range_offset, "estimate_range_offset");
  set(c.init_sigma_range_offset, "init_sigma_range_offset_m");
  set_flag(c.estimate_anchor_biases, "estimate_anchor_biases");
  set(c.init_sigma_anchor_bias, "init_sigma_anchor_bias_m");
  set(c.track.accel_psd_horizontal, "track.accel_psd_horizontal_m2_per_s3");
  set(c.track.accel_psd_vertical, "track.accel_psd_vertical_m2_per_s3");
  set(c.track.init_sigma_velocity, "track.init_sigma_velocity_m_per_s");
  set(c.track.init_sigma_vertical_velocity, "track.init_sigma_vertical_velocity_m_per_s");
  set(c.track.offset_rw, "track.offset_rw_m_per_sqrt_s");
  set(c.track.bias_rw, "track.bias_rw_m_per_sqrt_s");
  set(c.track.zupt_sigma, "track.zupt_sigma_m_per_s");
  set(c.track.height_sigma, "track.height_sigma_m");
  set(c.track.model_sigma, "track.model_sigma_m");
  set_vec(c.imu.noise.gyro_white, "imu.noise.gyro_white_rad_per_s_per_sqrt_hz");
  set_vec(c.imu.noise.accel_white, "imu.noise.accel_white_m_per_s2_per_sqrt_hz");
  set_vec(c.imu.noise.gyro_bias_rw, "imu.noise.gyro_bias_rw_rad_per_s2_per_sqrt_hz");
  set_vec(c.imu.noise.accel_bias_rw, "imu.noise.accel_bias_rw_m_per_s3_per_sqrt_hz");
  set(c.imu.gravity, "imu.gravity_m_per_s2");
  set_vec(c.imu.lever_arm, "imu.lever_arm_m");
  set(c.imu.max_dt, "imu.max_dt_s");
  set(c.imu.covariance_interval, "imu.covariance_interval_s");
  set(c.imu.init_sigma_accel_bias, "imu.init_sigma_accel_bias_m_per_s2");
  set(c.imu.init_sigma_gyro_bias, "imu.init_sigma_gyro_bias_rad_per_s");
  set_flag(c.imu.estimate_time_offset, "imu.estimate_time_offset");
  set(c.imu.init_sigma_time_offset, "imu.init_sigma_time_offset_s");
  set(c.imu.walks.td, "imu.time_offset_rw_s_per_sqrt_s");
  set(c.imu.walks.c, "imu.range_offset_rw_m_per_sqrt_s");
  set(c.imu.walks.b, "imu.anchor_bias_rw_m_per_sqrt_s");
  set_int(c.heading.hypotheses, "heading.hypotheses");
  set_flag(c.heading.prune, "heading.prune");
  set_int(c.heading.prune_epochs, "heading.prune_epochs");
  set(c.heading.prune_score_margin, "heading.prune_score_margin");
  set(c.heading.prune_max_yaw_sigma_deg, "heading.prune_max_yaw_sigma_deg");
  set(c.heading.prune_duplicate_deg, "heading.prune_duplicate_deg");
  set(c.heading.score_nis_cap, "heading.score_nis_cap");
  set_flag(c.zupt.enabled, "zupt.enabled");
  set(c.zupt.max_speed, "zupt.max_speed_m_per_s");
  set(c.zupt.max_accel, "zupt.max_accel_m_per_s2");
  set_int(c.zupt.every, "zupt.every");
  set(c.zupt.sigma_v, "zupt.sigma_v_m_per_s");
  set(c.zupt.sigma_rate, "zupt.sigma_rate_rad_per_s");
  set(c.static_detector.accel_std_max, "static_detector.accel_std_max_m_per_s2");
  set(c.static_detector.gyro_std_max, "static_detector.gyro_std_max_rad_per_s");
  set(c.static_detector.gyro_mean_max, "static_detector.gyro_mean_max_rad_per_s");
  set(c.static_detector.accel_drift_max, "static_detector.accel_drift_max_m_per_s2");
  set_int(c.integrity.window, "integrity.window");
  set(c.integrity.lost_fraction, "integrity.lost_fraction");
  set_int(c.integrity.lost_run, "integrity.lost_run");
  set(c.integrity.inconsistent_median, "integrity.inconsistent_median");
  set_int(c.integrity.min_short, "integrity.min_short");
  set(c.imu_timeout, "imu_timeout_s");
  set(c.imu_retry, "imu_retry_s");
  set(c.imu_loss_margin, "imu_loss_margin");
  set_int(c.imu_disagreement_epochs, "imu_disagreement_epochs");
  set(c.output_sigma, "output_sigma_m");
  set(c.quality_max_sigma, "quality_max_sigma_m");
  set(c.quality_max_hdop, "quality_max_hdop");
  set(c.reinit_hold, "reinit_hold_s");
  set(c.collinear_angle_sigma, "collinear_angle_sigma_rad");

  const json j = tag_config_json(c);
  const json defaults = tag_config_json(TagConfig{});
  std::set<std::string> seen;
  for_each_leaf(j, "", [&](const std::string& path, const json& v) {
    INFO(path);
    seen.insert(path);
    REQUIRE(expected.count(path) == 1);  // a key this test does not know
    CHECK(v == expected.at(path));
    std::string pointer = "/" + path;
    for (char& ch : pointer) if (ch == '.') ch = '/';
    CHECK(v != defaults.at(json::json_pointer(pointer)));  // the field really was changed
  });
  for (const auto& [path, value] : expected) {
    INFO(path);
    CHECK(seen.count(path) == 1);  // a field the JSON leaves out
  }
  CHECK(seen.size() == expected.size());
  // And through text: the compact line parses back to the same values.
  CHECK(json::parse(j.dump()) == j);
}

TEST_CASE("the estimator configuration JSON is updated with TagConfig") {
  // A field added to TagConfig (or to any config nested in it) changes these sizes: add it to
  // server/pipeline/tag_config_json.cpp (with its unit), docs and the test above, then the size
  // here. The sizes are those of the fields listed above with their alignment padding (x86-64:
  // double 8, int 4, bool and enum 1, Vec3 24).
  namespace f = uwbfuse::fusion;
  INFO("TagConfig changed: list the new field in server/pipeline/tag_config_json.cpp, then update this test");
  CHECK(sizeof(f::update::RobustConfig) == 48);         // 5 doubles, 1 bool (padded to 8)
  CHECK(sizeof(f::update::RangeUpdateOptions) == 16);   // int (padded), double
  CHECK(sizeof(f::filter::TrackConfig) == 72);          // 9 doubles
  CHECK(sizeof(f::state::ImuNoiseDensities) == 96);     // 4 Vec3
  CHECK(sizeof(f::state::ParameterWalks) == 24);        // 3 doubles
  CHECK(sizeof(f::filter::ImuFilterConfig) == 200);     // noise, 6 doubles, Vec3, bool (padded), walks
  CHECK(sizeof(f::engine::HeadingBankConfig) == 48);    // int, bool, int (12 padded to 16), 4 doubles
  CHECK(sizeof(f::update::ZeroVelocityConfig) == 48);   // bool (padded), 2 doubles, int (padded), 2 doubles
  CHECK(sizeof(f::update::StaticDetectorConfig) == 32); // 4 doubles
  CHECK(sizeof(f::engine::IntegrityConfig) == 40);      // int, double, int, double, int (ints padded)
  CHECK(sizeof(TagConfig) == 664);
}
