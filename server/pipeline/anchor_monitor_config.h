#pragma once
// The "anchor_monitor" field of the serve configuration file (docs/configuration.md): the
// moved-anchor alarm's noise, hold and window (docs/commissioning.md, "Moved-anchor alarm").
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "fusion/survey/moved_anchor_monitor.h"

namespace uwbfuse::pipeline {

// {"sigma_m": 0.05, "sigma_floor_m": 0.02, "hold_s": 60, "clear_s": 10, "window_s": 20}. Throws
// ConfigError naming the field (prefix `field`).
fusion::survey::MovedAnchorConfig parse_anchor_monitor_config(const nlohmann::json& doc, const std::string& field);
nlohmann::json to_json(const fusion::survey::MovedAnchorConfig& c);

}  // namespace uwbfuse::pipeline
