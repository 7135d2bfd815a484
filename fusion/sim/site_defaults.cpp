// Each site scenario's defaults (docs/simulator.md, "Site scenarios", lists them). The models'
// own defaults (imu_model.h, range_model.h, anchor_range_model.h) are a consumer MEMS IMU and a
// calibrated DW1000 kit; a scenario changes what its site and vehicle make different.
#include "fusion/sim/site_scenario.h"

namespace uwbfuse::fusion::sim {

SiteScenarioConfig default_site_config(SiteKind kind) {
  SiteScenarioConfig c;
  switch (kind) {
    case SiteKind::CeilingCart:
      c.duration_s = 120.0;
      c.lever_arm = Vec3(0.08, 0.0, 0.20);  // antenna on a short mast, ahead of the axle
      c.mount_rpy_deg = Vec3(0.6, -0.4, 0.9);
      c.ranges.common_offset_m = 0.06;
      c.ranges.anchor_bias_min_m = -0.02;
      c.ranges.anchor_bias_max_m = 0.03;
      c.ranges.outlier_probability = 0.03;  // people, monitors, the cart's own frame
      c.ranges.burst_rate_hz = 1.0 / 30.0;  // someone standing between tag and anchor
      c.ranges.burst_min_s = 0.5;
      c.ranges.burst_max_s = 2.5;
      c.ranges.burst_excess_min_m = 0.2;
      c.ranges.burst_excess_max_m = 0.8;
      break;
    case SiteKind::Drone:
      c.duration_s = 80.0;
      c.lever_arm = Vec3(0.0, 0.0, 0.07);  // antenna on top of the frame
      c.mount_rpy_deg = Vec3(0.3, 0.5, 0.0);
      c.imu.vibration_accel_rms = 0.35;
      c.imu.vibration_gyro_rms = 0.02;
      c.ranges.common_offset_m = 0.04;
      c.ranges.anchor_bias_min_m = -0.015;
      c.ranges.anchor_bias_max_m = 0.025;
      c.ranges.outlier_probability = 0.02;
      c.ranges.outlier_min_m = 0.08;
      c.ranges.outlier_mean_m = 0.25;
      c.ranges.dropout_probability = 0.03;
      break;
    case SiteKind::Hall:
      c.duration_s = 180.0;
      c.lever_arm = Vec3(0.04, 0.0, 0.12);
      c.mount_rpy_deg = Vec3(0.5, 0.8, -0.6);
      c.ranges.sigma_m = 0.03;
      c.ranges.sigma_per_m = 0.0015;
      c.ranges.common_offset_m = 0.05;
      c.ranges.anchor_bias_min_m = -0.03;
      c.ranges.anchor_bias_max_m = 0.04;
      c.ranges.outlier_probability = 0.025;
      c.ranges.outlier_mean_m = 0.40;
      c.ranges.burst_rate_hz = 1.0 / 6.0;  // racks and loads in the way
      c.ranges.burst_min_s = 0.5;
      c.ranges.burst_max_s = 3.0;
      c.ranges.burst_excess_min_m = 0.3;
      c.ranges.burst_excess_max_m = 2.0;
      c.ranges.dropout_probability = 0.03;
      c.ranges.max_range_m = 45.0;
      c.ranges.dropout_ramp_start_m = 30.0;
      c.anchor_ranges.max_range_m = 35.0;
      c.anchor_ranges.nlos_probability = 0.05;
      break;
    case SiteKind::Corridor:
      c.duration_s = 120.0;
      c.lever_arm = Vec3(0.02, 0.0, 0.06);
      c.mount_rpy_deg = Vec3(1.0, -0.8, 2.0);  // on a shoulder strap
      c.ranges.common_offset_m = 0.05;
      c.ranges.anchor_bias_min_m = -0.02;
      c.ranges.anchor_bias_max_m = 0.03;
      c.ranges.outlier_probability = 0.03;
      c.ranges.burst_rate_hz = 1.0 / 15.0;  // people passing, doors
      c.ranges.burst_min_s = 0.5;
      c.ranges.burst_max_s = 2.0;
      c.ranges.burst_excess_min_m = 0.2;
      c.ranges.burst_excess_max_m = 0.9;
      c.ranges.max_range_m = 35.0;
      c.ranges.dropout_ramp_start_m = 25.0;
      c.anchor_ranges.max_range_m = 25.0;
      break;
    case SiteKind::Handheld:
      c.duration_s = 90.0;
      c.lever_arm = Vec3(0.14, -0.06, 0.09);  // 0.177 m: antenna at the end of the rig
      c.imu.rate_hz = 200.0;
      c.imu.time_offset_s = 0.030;             // stamps late by 30 ms
      c.imu.drop_probability_max = 1.0;        // 200 Hz down to 100 Hz and back
      c.imu.drop_period_s = 15.0;
      c.ranges.sigma_m = 0.03;
      c.ranges.common_offset_m = 0.0;
      c.ranges.anchor_bias_min_m = 0.20;       // uncalibrated antenna delays
      c.ranges.anchor_bias_max_m = 0.50;
      c.ranges.outlier_probability = 0.115;    // the holder's body and arm in the way
      c.ranges.outlier_min_m = 0.10;
      c.ranges.outlier_mean_m = 0.50;
      c.ranges.dropout_probability = 0.03;
      c.anchor_ranges.common_bias_m = 0.30;    // the anchors' delays are not calibrated either
      break;
  }
  return c;
}

}  // namespace uwbfuse::fusion::sim
