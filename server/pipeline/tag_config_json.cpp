#include "server/pipeline/tag_config_json.h"

#include <cmath>

namespace uwbfuse::pipeline {
namespace {

using nlohmann::json;

// NaN means "not set" in TagConfig (tag_height): JSON has no NaN, and null says it plainly.
json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json vec(const fusion::Vec3& v) { return json::array({num(v.x()), num(v.y()), num(v.z())}); }

json noise_json(const fusion::state::ImuNoiseDensities& n) {
  return {{"gyro_white_rad_per_s_per_sqrt_hz", vec(n.gyro_white)},
          {"accel_white_m_per_s2_per_sqrt_hz", vec(n.accel_white)},
          {"gyro_bias_rw_rad_per_s2_per_sqrt_hz", vec(n.gyro_bias_rw)},
          {"accel_bias_rw_m_per_s3_per_sqrt_hz", vec(n.accel_bias_rw)}};
}

json robust_json(const fusion::update::RobustConfig& r) {
  return {{"huber_k_sigmas", num(r.huber_k)},
          {"reject_nu_sigmas", num(r.reject_nu)},
          {"use_first_path", r.use_first_path},
          {"los_gap_db", num(r.los_gap_db)},
          {"db_per_sigma", num(r.db_per_sigma)},
          {"max_first_path_inflation", num(r.max_first_path_inflation)}};
}

json iterated_json(const fusion::update::RangeUpdateOptions& o) {
  return {{"max_iterations", o.max_iterations}, {"iterate_above_m", num(o.iterate_above_m)}};
}

json track_json(const fusion::filter::TrackConfig& t) {
  return {{"accel_psd_horizontal_m2_per_s3", num(t.accel_psd_horizontal)},
          {"accel_psd_vertical_m2_per_s3", num(t.accel_psd_vertical)},
          {"init_sigma_velocity_m_per_s", num(t.init_sigma_velocity)},
          {"init_sigma_vertical_velocity_m_per_s", num(t.init_sigma_vertical_velocity)},
          {"offset_rw_m_per_sqrt_s", num(t.offset_rw)},
          {"bias_rw_m_per_sqrt_s", num(t.bias_rw)},
          {"zupt_sigma_m_per_s", num(t.zupt_sigma)},
          {"height_sigma_m", num(t.height_sigma)},
          {"model_sigma_m", num(t.model_sigma)}};
}

json imu_json(const fusion::filter::ImuFilterConfig& e) {
  return {{"noise", noise_json(e.noise)},
          {"gravity_m_per_s2", num(e.gravity)},
          {"lever_arm_m", vec(e.lever_arm)},
          {"max_dt_s", num(e.max_dt)},
          {"covariance_interval_s", num(e.covariance_interval)},
          {"init_sigma_accel_bias_m_per_s2", num(e.init_sigma_accel_bias)},
          {"init_sigma_gyro_bias_rad_per_s", num(e.init_sigma_gyro_bias)},
          {"estimate_time_offset", e.estimate_time_offset},
          {"init_sigma_time_offset_s", num(e.init_sigma_time_offset)},
          {"time_offset_rw_s_per_sqrt_s", num(e.walks.td)},
          {"range_offset_rw_m_per_sqrt_s", num(e.walks.c)},
          {"anchor_bias_rw_m_per_sqrt_s", num(e.walks.b)}};
}

json heading_json(const fusion::engine::HeadingBankConfig& h) {
  return {{"hypotheses", h.hypotheses},
          {"prune", h.prune},
          {"prune_epochs", h.prune_epochs},
          {"prune_score_margin", num(h.prune_score_margin)},
          {"prune_max_yaw_sigma_deg", num(h.prune_max_yaw_sigma_deg)},
          {"prune_duplicate_deg", num(h.prune_duplicate_deg)},
          {"score_nis_cap", num(h.score_nis_cap)}};
}

json zupt_json(const fusion::update::ZeroVelocityConfig& z) {
  return {{"enabled", z.enabled},
          {"max_speed_m_per_s", num(z.max_speed)},
          {"max_accel_m_per_s2", num(z.max_accel)},
          {"every", z.every},
          {"sigma_v_m_per_s", num(z.sigma_v)},
          {"sigma_rate_rad_per_s", num(z.sigma_rate)}};
}

json static_detector_json(const fusion::update::StaticDetectorConfig& s) {
  return {{"accel_std_max_m_per_s2", num(s.accel_std_max)},
          {"gyro_std_max_rad_per_s", num(s.gyro_std_max)},
          {"gyro_mean_max_rad_per_s", num(s.gyro_mean_max)},
          {"accel_drift_max_m_per_s2", num(s.accel_drift_max)}};
}

json integrity_json(const fusion::engine::IntegrityConfig& i) {
  return {{"window", i.window},
          {"lost_fraction", num(i.lost_fraction)},
          {"lost_run", i.lost_run},
          {"inconsistent_median", num(i.inconsistent_median)},
          {"min_short", i.min_short}};
}

}  // namespace

json tag_config_json(const fusion::TagConfig& c) {
  return {{"tag_height_m", num(c.tag_height)},
          {"anchor_plane_side", fusion::to_string(c.anchor_plane_side)},
          {"floor_z_m", num(c.floor_z)},
          {"use_imu", c.use_imu},
          {"range_sigma_m", num(c.range_sigma)},
          {"range_sigma_per_m", num(c.range_sigma_per_m)},
          {"uwb_fix_range_sigma_m", num(c.uwb_fix_range_sigma)},
          {"robust", robust_json(c.robust)},
          {"iterated", iterated_json(c.iterated)},
          {"estimate_range_offset", c.estimate_range_offset},
          {"init_sigma_range_offset_m", num(c.init_sigma_range_offset)},
          {"estimate_anchor_biases", c.estimate_anchor_biases},
          {"init_sigma_anchor_bias_m", num(c.init_sigma_anchor_bias)},
          {"track", track_json(c.track)},
          {"imu", imu_json(c.imu)},
          {"heading", heading_json(c.heading)},
          {"zupt", zupt_json(c.zupt)},
          {"static_detector", static_detector_json(c.static_detector)},
          {"integrity", integrity_json(c.integrity)},
          {"imu_timeout_s", num(c.imu_timeout)},
          {"imu_retry_s", num(c.imu_retry)},
          {"imu_loss_margin", num(c.imu_loss_margin)},
          {"imu_disagreement_epochs", c.imu_disagreement_epochs},
          {"output_sigma_m", num(c.output_sigma)},
          {"quality_max_sigma_m", num(c.quality_max_sigma)},
          {"quality_max_hdop", num(c.quality_max_hdop)},
          {"reinit_hold_s", num(c.reinit_hold)},
          {"collinear_angle_sigma_rad", num(c.collinear_angle_sigma)}};
}

}  // namespace uwbfuse::pipeline
