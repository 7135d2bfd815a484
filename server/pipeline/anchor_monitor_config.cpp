#include "server/pipeline/anchor_monitor_config.h"

#include <nlohmann/json.hpp>

#include "server/pipeline/config_fields.h"

namespace uwbfuse::pipeline {

fusion::survey::MovedAnchorConfig parse_anchor_monitor_config(const nlohmann::json& doc, const std::string& field) {
  fusion::survey::MovedAnchorConfig c;
  const config_fields::Fields f(doc, field, {"sigma_m", "sigma_floor_m", "hold_s", "clear_s", "window_s"});
  c.sigma_m = f.number("sigma_m", c.sigma_m, 0.001, 1.0);
  c.sigma_floor_m = f.number("sigma_floor_m", c.sigma_floor_m, 0.0, 1.0);
  c.hold_s = f.number("hold_s", c.hold_s, 1.0, 86400.0);
  c.clear_s = f.number("clear_s", c.clear_s, 0.0, 3600.0);
  c.window_s = f.number("window_s", c.window_s, 1.0, 600.0);
  return c;
}

nlohmann::json to_json(const fusion::survey::MovedAnchorConfig& c) {
  return {{"sigma_m", c.sigma_m}, {"sigma_floor_m", c.sigma_floor_m}, {"hold_s", c.hold_s}, {"clear_s", c.clear_s},
          {"window_s", c.window_s}};
}

}  // namespace uwbfuse::pipeline
