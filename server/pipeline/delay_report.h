#pragma once
// The antenna-delay calibration's results in words and JSON, the same for `uwbfuse
// calibrate-delays` and the dashboard's wizard (POST /api/v1/calibration/tag-delay): delays in
// m, cm and DW1000 ticks with their 1-sigmas, residual biases in cm, and a verdict.
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "fusion/survey/antenna_delay.h"

namespace uwbfuse::pipeline {

// Beyond these the result is reported as questionable (the verdict says why and what to do).
constexpr double kDelaySigmaWarnM = 0.02;    // a delay's 1-sigma above 2 cm
constexpr double kResidualWarnM = 0.10;      // an anchor's residual bias beyond 10 cm: NLOS, reflection

struct DelayVerdict {
  bool good = false;     // usable as it is
  std::string words;     // one or two sentences for people
};

// `anchor_ids[k]` names result.residual_bias_m[k].
DelayVerdict tag_delay_verdict(const std::string& tag, const fusion::survey::TagDelayResult& r,
                               const std::vector<std::string>& anchor_ids);
DelayVerdict anchor_delays_verdict(const fusion::survey::AnchorDelayResult& r, const std::vector<std::string>& anchor_ids);

// {"delta_m", "delta_cm", "ticks", "sigma_m", "sigma_cm", "sigma_ticks"}
nlohmann::json delay_json(const fusion::survey::DelayEstimate& d);
// {"ok", "tag": delay_json, "anchors": [{"id", "residual_bias_cm", "residual_bias_m", "count"}], "verdict", "good"}
nlohmann::json tag_delay_json(const std::string& tag, const fusion::survey::TagDelayResult& r,
                              const std::vector<std::string>& anchor_ids);

}  // namespace uwbfuse::pipeline
