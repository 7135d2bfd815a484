// REST handlers of the IMU tools (docs/api.md "IMU tools"): an upload starts a calibration or an
// Allan analysis on the server's IMU job thread; GET /api/v1/imu/jobs/{id} follows it. The files'
// parsing and the fields' meaning are the ImuJobControl's; here: parameters, the body, errors.
// Starting needs `admin` (the dispatcher checks); the body limit of these two routes is the HTTP
// layer's --max-upload-bytes, not --max-body-bytes.
#include "server/api/rest_api.h"
#include "server/api/rest_util.h"

namespace uwbfuse::server::api {
namespace {

using nlohmann::json;

HttpResponse no_jobs() {
  return error_response(503, "unavailable", "this server runs no IMU jobs (`uwbfuse serve` does)");
}

HttpResponse started(ControlAnswer a) {
  if (auto* body = std::get_if<json>(&a)) return json_response(*body, 202);
  const auto& e = std::get<ControlError>(a);
  return error_response(e.status, e.code, e.message);
}

}  // namespace

HttpResponse RestApi::start_imu_calibration(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  if (!imu_jobs_) return no_jobs();
  json body;
  if (auto e = parse_object(req, R"({"acc":"0.0 0.01 -0.02 9.81\n...","gyro":"0.0 0.001 0.002 -0.001\n..."})", body))
    return std::move(*e);
  if (auto e = unknown_fields(body, {"acc", "gyro", "acc_name", "gyro_name", "g_m_s2", "init_static_s",
                                     "min_interval_samples", "acc_use_means", "select"}))
    return std::move(*e);
  return started(imu_jobs_->start_calibration(body));
}

HttpResponse RestApi::start_imu_allan(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  if (!imu_jobs_) return no_jobs();
  json body;
  if (auto e = parse_object(req, R"({"rates":"0.001 -0.002 0.0005\n...","rate_hz":100})", body)) return std::move(*e);
  if (auto e = unknown_fields(body, {"rates", "name", "rate_hz", "sensor", "units", "taus"})) return std::move(*e);
  return started(imu_jobs_->start_allan(body));
}

HttpResponse RestApi::get_imu_job(const HttpRequest& req, std::int64_t id) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  if (!imu_jobs_) return no_jobs();
  if (auto j = imu_jobs_->job(id)) return json_response(*j);
  return error_response(404, "not_found", "no IMU job " + std::to_string(id) + " is kept (the newest ones are: " +
                                              imu_jobs_->kept_ids().dump() + "); start one with POST /api/v1/imu/allan or /calibration");
}

}  // namespace uwbfuse::server::api
