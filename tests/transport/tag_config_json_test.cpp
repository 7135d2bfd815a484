// The effective estimator configuration as `serve` logs and stores it and `replay` prints it
// (server/pipeline/tag_config_json.h): every field, units in the key names, NaN as null.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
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
  CHECK(j["tight_coupling"] == TagConfig{}.tight_coupling);
  CHECK(j["ekf"]["lever_arm_m"] == json::array({0.0, 0.0, 0.0}));
  CHECK(j["ekf"]["init_sigma_anchor_bias_m"] == TagConfig{}.ekf.init_sigma_anchor_bias);
  CHECK(j["cv"]["range_sigma_m"] == TagConfig{}.cv.range_sigma);
  CHECK(j["static_detector"]["gyro_mean_max_rad_per_s"] == TagConfig{}.static_detector.gyro_mean_max);
  CHECK(j["ekf"]["noise"]["gyro_white_rad_per_s_per_sqrt_hz"].size() == 3);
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
  c.ekf.lever_arm = uwbfuse::fusion::Vec3(0.1, -0.2, 0.3);
  c.ekf.init_sigma_anchor_bias = 0.03;
  const json j = tag_config_json(c);
  CHECK(j["tag_height_m"] == 1.0);
  CHECK(j["anchor_plane_side"] == "above");
  CHECK(j["floor_z_m"] == -2.5);
  CHECK(j["use_imu"] == false);
  CHECK(j["estimate_anchor_biases"] == true);
  CHECK(j["ekf"]["lever_arm_m"] == json::array({0.1, -0.2, 0.3}));
  CHECK(j["ekf"]["init_sigma_anchor_bias_m"] == 0.03);
  c.anchor_plane_side = uwbfuse::fusion::PlaneSide::Below;
  CHECK(tag_config_json(c)["anchor_plane_side"] == "below");
}

TEST_CASE("every number of the estimator configuration JSON says its unit") {
  // The suffixes docs/configuration.md lists; a key without one must be a count or a
  // dimensionless number, and is named here. A new field of TagConfig needs one or the other.
  const std::vector<std::string> units = {"_m", "_s", "_deg", "_rad", "_m_per_s", "_m_per_s2", "_rad_per_s",
                                          "_m_per_sqrt_s", "_m2_per_s3", "_m2_per_s", "_per_sqrt_hz", "_chi2"};
  const std::set<std::string> unitless = {"noise_inflation", "yaw_hypotheses", "prune_epochs", "prune_score_margin",
                                          "zupt_every", "anchor_biases", "max_consecutive_rejections",
                                          "max_outvoted_rejections", "max_consecutive_range_rejections",
                                          "range_window", "reopenings_before_lost", "plane_side"};
  std::size_t numbers = 0;
  for_each_leaf(tag_config_json(TagConfig{}), "", [&](const std::string& path, const json& v) {
    const bool numeric = v.is_number() || (v.is_array() && !v.empty() && v[0].is_number()) || path == "tag_height_m";
    if (!numeric) return;
    ++numbers;
    const std::string key = last_key(path);
    bool has_unit = false;
    for (const auto& u : units) has_unit = has_unit || ends_with(key, u);
    INFO(path);
    CHECK((has_unit || unitless.count(key) == 1));
  });
  CHECK(numbers > 60);
}

TEST_CASE("the estimator configuration JSON is updated with TagConfig") {
  // A field added to TagConfig (or to its ekf, cv, static_detector configs) changes these sizes:
  // add it to server/pipeline/tag_config_json.cpp (with its unit) and docs, then the size here.
  INFO("TagConfig changed: list the new field in server/pipeline/tag_config_json.cpp, then update this test");
  CHECK(sizeof(uwbfuse::fusion::ekf::ImuEkfConfig) == 296);
  CHECK(sizeof(uwbfuse::fusion::ekf::ConstantVelocityConfig) == 136);
  CHECK(sizeof(uwbfuse::fusion::ekf::StaticDetectorConfig) == 24);
  CHECK(sizeof(TagConfig) == 576);
}
