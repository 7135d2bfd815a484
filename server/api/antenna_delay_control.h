#pragma once
// What the REST API asks of the running pipeline about antenna delays (docs/api.md, "Antenna
// delays" and "Calibration"): the delays in force and stored, a PUT of some devices' delays, and
// the live tag-delay calibration. Implemented by `serve` (server/cli/serve_delays.h), which owns
// the store rows, the configuration's delays and the run's mailbox; the handlers
// (rest_antenna_delays.cpp) own the HTTP side: roles, bodies, errors.
#include <optional>
#include <string>
#include <variant>

#include <nlohmann/json.hpp>

#include "fusion/types/measurements.h"

namespace uwbfuse::server::api {

struct ControlError {
  unsigned status = 400;
  std::string code = "bad_body";
  std::string message;
};
using ControlAnswer = std::variant<nlohmann::json, ControlError>;

class AntennaDelayControl {
 public:
  virtual ~AntennaDelayControl() = default;
  // {"in_force": {"anchors": {...}, "tags": {...}}, "precedence": "..."}
  virtual nlohmann::json delays() = 0;
  // The body of PUT /api/v1/antenna-delays, already a JSON object: validated, stored, applied.
  virtual ControlAnswer put_delays(const nlohmann::json& body) = 0;
  // Starts collecting `tag`'s ranges at `point` (m) for duration_s; an error if one is running.
  virtual std::optional<ControlError> start_tag_delay(const std::string& tag, const fusion::Vec3& point,
                                                      const std::string& point_name, double duration_s) = 0;
  virtual nlohmann::json tag_delay() = 0;
  // Stores and applies the finished job's delay; an error when there is none.
  virtual ControlAnswer apply_tag_delay() = 0;
};

}  // namespace uwbfuse::server::api
