#include "server/pipeline/tag_config_json.h"

#include <cmath>

namespace uwbfuse::pipeline {
namespace {

using nlohmann::json;

// NaN means "not set" in TagConfig (tag_height): JSON has no NaN, and null says it plainly.
json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json vec(const fusion::Vec3& v) { return json::array({num(v.x()), num(v.y()), num(v.z())}); }

json noise_json(const fusion::ekf::ImuNoiseDensities& n) {
  return {{"gyro_white_rad_per_s_per_sqrt_hz", vec(n.gyro_white)},
          {"accel_white_m_per_s2_per_sqrt_hz", vec(n.accel_white)},
          {"gyro_bias_rw_rad_per_s2_per_sqrt_hz", vec(n.gyro_bias_rw)},
          {"accel_bias_rw_m_per_s3_per_sqrt_hz", vec(n.accel_bias_rw)}};
}

json ekf_json(const fusion::ekf::ImuEkfConfig& e) {
  return {{"noise", noise_json(e.noise)},
          {"noise_inflation", num(e.noise_inflation)},
          {"gravity_m_per_s2", num(e.gravity)},
          {"lever_arm_m", vec(e.lever_arm)},
          {"max_dt_s", num(e.max_dt)},
          {"init_sigma_velocity_m_per_s", num(e.init_sigma_velocity)},
          {"init_sigma_tilt_rad", num(e.init_sigma_tilt)},
          {"init_sigma_yaw_rad", num(e.init_sigma_yaw)},
          {"init_sigma_accel_bias_m_per_s2", num(e.init_sigma_accel_bias)},
          {"init_sigma_gyro_bias_rad_per_s", num(e.init_sigma_gyro_bias)},
          {"estimate_range_offset", e.estimate_range_offset},
          {"init_sigma_range_offset_m", num(e.init_sigma_range_offset)},
          {"range_offset_rw_m_per_sqrt_s", num(e.range_offset_rw)},
          {"anchor_biases", e.anchor_biases},
          {"init_sigma_anchor_bias_m", num(e.init_sigma_anchor_bias)},
          {"anchor_bias_rw_m_per_sqrt_s", num(e.anchor_bias_rw)},
          {"position_gate_chi2", num(e.position_gate)},
          {"range_gate_chi2", num(e.range_gate)},
          {"range_sigma_m", num(e.range_sigma)},
          {"max_consecutive_rejections", e.max_consecutive_rejections},
          {"max_outvoted_rejections", e.max_outvoted_rejections},
          {"height_sigma_m", num(e.height_sigma)},
          {"zupt_sigma_m_per_s", num(e.zupt_sigma)},
          {"zero_rate_sigma_rad_per_s", num(e.zero_rate_sigma)},
          {"reset_sigma_velocity_m_per_s", num(e.reset_sigma_velocity)}};
}

json cv_json(const fusion::ekf::ConstantVelocityConfig& c) {
  return {{"accel_psd_m2_per_s3", num(c.accel_psd)},
          {"init_sigma_velocity_m_per_s", num(c.init_sigma_velocity)},
          {"position_gate_chi2", num(c.position_gate)},
          {"max_consecutive_rejections", c.max_consecutive_rejections},
          {"height_sigma_m", num(c.height_sigma)},
          {"range_accel_psd_m2_per_s3", num(c.range_accel_psd)},
          {"range_vertical_accel_psd_m2_per_s3", num(c.range_vertical_accel_psd)},
          {"range_init_sigma_velocity_m_per_s", num(c.range_init_sigma_velocity)},
          {"range_gate_chi2", num(c.range_gate)},
          {"range_sigma_m", num(c.range_sigma)},
          {"max_consecutive_range_rejections", c.max_consecutive_range_rejections},
          {"range_window", c.range_window},
          {"recovery_sigma_position_m", num(c.recovery_sigma_position)},
          {"recovery_sigma_velocity_m_per_s", num(c.recovery_sigma_velocity)},
          {"reopenings_before_lost", c.reopenings_before_lost},
          {"estimate_anchor_offsets", c.estimate_anchor_offsets},
          {"offset_init_sigma_m", num(c.offset_init_sigma)},
          {"offset_psd_m2_per_s", num(c.offset_psd)},
          {"plane_side", c.plane_side}};
}

json static_detector_json(const fusion::ekf::StaticDetectorConfig& s) {
  return {{"accel_std_max_m_per_s2", num(s.accel_std_max)},
          {"gyro_std_max_rad_per_s", num(s.gyro_std_max)},
          {"gyro_mean_max_rad_per_s", num(s.gyro_mean_max)}};
}

}  // namespace

json tag_config_json(const fusion::TagConfig& c) {
  return {{"tag_height_m", num(c.tag_height)},
          {"anchor_plane_side", fusion::to_string(c.anchor_plane_side)},
          {"floor_z_m", num(c.floor_z)},
          {"use_imu", c.use_imu},
          {"range_sigma_m", num(c.range_sigma)},
          {"tight_coupling", c.tight_coupling},
          {"estimate_range_offset", c.estimate_range_offset},
          {"estimate_anchor_biases", c.estimate_anchor_biases},
          {"yaw_hypotheses", c.yaw_hypotheses},
          {"prune_hypotheses", c.prune_hypotheses},
          {"prune_epochs", c.prune_epochs},
          {"prune_score_margin", num(c.prune_score_margin)},
          {"prune_max_yaw_sigma_deg", num(c.prune_max_yaw_sigma_deg)},
          {"prune_duplicate_deg", num(c.prune_duplicate_deg)},
          {"output_sigma_m", num(c.output_sigma)},
          {"imu_timeout_s", num(c.imu_timeout)},
          {"zupt_max_speed_m_per_s", num(c.zupt_max_speed)},
          {"zupt_max_accel_m_per_s2", num(c.zupt_max_accel)},
          {"zupt_every", c.zupt_every},
          {"zupt", c.zupt},
          {"ekf", ekf_json(c.ekf)},
          {"cv", cv_json(c.cv)},
          {"static_detector", static_detector_json(c.static_detector)}};
}

}  // namespace uwbfuse::pipeline
