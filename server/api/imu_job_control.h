#pragma once
// What the REST handlers of /api/v1/imu ask of the server's IMU jobs (server/imu/imu_jobs.h
// implements it; the api library does not link it): start a calibration or an Allan analysis on
// uploaded files, and read a job's progress and result. The handlers own roles and the JSON body;
// the implementation owns the fields' meaning, the files' parsing and the one worker thread.
#include <cstdint>
#include <optional>

#include <nlohmann/json.hpp>

#include "server/api/antenna_delay_control.h"  // ControlAnswer, ControlError

namespace uwbfuse::server::api {

class ImuJobControl {
 public:
  virtual ~ImuJobControl() = default;
  // The body of POST /api/v1/imu/calibration or /allan, a JSON object with known fields only (the
  // handler checked): the job's status (202) or why not (400 naming the field or the file's line,
  // 409 while another job runs).
  virtual ControlAnswer start_calibration(const nlohmann::json& body) = 0;
  virtual ControlAnswer start_allan(const nlohmann::json& body) = 0;
  // GET /api/v1/imu/jobs/{id}; nullopt when no such job is kept.
  virtual std::optional<nlohmann::json> job(std::int64_t id) const = 0;
  // The ids kept, for the 404's message (oldest first).
  virtual nlohmann::json kept_ids() const = 0;
};

}  // namespace uwbfuse::server::api
