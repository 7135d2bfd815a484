#include "server/cli/serve_delays.h"

#include <chrono>

#include "server/log/logger.h"
#include "server/os/wall_clock.h"
#include "server/pipeline/live_config.h"

namespace uwbfuse::cli {

namespace {

using nlohmann::json;
constexpr const char* kPrecedence =
    "the configuration file's antenna_delays are the base; delays stored in the database (PUT /api/v1/antenna-delays, "
    "an applied calibration) win for their devices";

pipeline::AntennaDelays from_rows(const std::vector<server::store::AntennaDelayRecord>& rows) {
  pipeline::AntennaDelays out;
  for (const auto& r : rows)
    (r.kind == "anchor" ? out.anchors : out.tags)[r.id] = {r.delta_m, r.sigma_m, r.source, r.updated_ts};
  return out;
}

}  // namespace

ServeDelays::ServeDelays(server::store::Store& store, pipeline::AntennaDelays from_config) : store_(store) {
  const pipeline::AntennaDelays stored = from_rows(store_.antenna_delays());
  current_ = pipeline::overlay(std::move(from_config), stored);
  if (!current_.empty())
    log::info("antenna_delays", {{"in_force", pipeline::to_json(current_).dump()},
                                 {"stored_devices", std::to_string(stored.anchors.size() + stored.tags.size())}});
}

void ServeDelays::store_and_apply(const pipeline::AntennaDelays& changes) {
  std::vector<server::store::AntennaDelayRecord> rows;
  for (const auto& [id, d] : changes.anchors) rows.push_back({"anchor", id, d.delta_m, d.sigma_m, d.source, d.updated_ts});
  for (const auto& [id, d] : changes.tags) rows.push_back({"tag", id, d.delta_m, d.sigma_m, d.source, d.updated_ts});
  store_.put_antenna_delays(rows);
  current_ = pipeline::overlay(current_, changes);
  if (pipeline_.post) pipeline_.post(current_);
  log::info("antenna_delays_changed", {{"changed", pipeline::to_json(changes).dump()}});
}

json ServeDelays::delays() {
  std::lock_guard lock(mu_);
  json out = pipeline::to_json(current_);
  out["precedence"] = kPrecedence;
  return out;
}

server::api::ControlAnswer ServeDelays::put_delays(const json& body) {
  pipeline::AntennaDelays changes;
  try {
    changes = pipeline::parse_antenna_delays(body, "", "PUT /api/v1/antenna-delays");
  } catch (const pipeline::ConfigError& e) {
    return server::api::ControlError{400, "bad_body", e.what()};
  }
  if (changes.empty()) return server::api::ControlError{400, "bad_body", "give at least one device under \"anchors\" or \"tags\""};
  const std::int64_t ts = server::os::wall_clock_ms();
  for (auto* kind : {&changes.anchors, &changes.tags})
    for (auto& [id, d] : *kind) {
      d.source = "PUT /api/v1/antenna-delays";  // how it was obtained: an admin's PUT, whatever the body says
      d.updated_ts = ts;
    }
  {
    std::lock_guard lock(mu_);
    store_and_apply(changes);
  }
  return delays();
}

std::optional<server::api::ControlError> ServeDelays::start_tag_delay(const std::string& tag, const fusion::Vec3& point,
                                                                      const std::string& point_name, double duration_s) {
  if (!pipeline_.job) return server::api::ControlError{503, "unavailable", "no pipeline is running"};
  std::string why;
  if (!pipeline_.job->start({tag, point, point_name, duration_s}, why)) return server::api::ControlError{409, "conflict", why};
  log::info("tag_delay_started", {{"tag", tag}, {"point", point_name}, {"duration_s", std::to_string(duration_s)}});
  return std::nullopt;
}

json ServeDelays::tag_delay() {
  if (!pipeline_.job) return {{"state", "idle"}};
  return pipeline_.job->status();
}

server::api::ControlAnswer ServeDelays::apply_tag_delay() {
  const auto r = pipeline_.job ? pipeline_.job->result() : std::nullopt;
  if (!r)
    return server::api::ControlError{409, "conflict",
                                     "no finished tag-delay calibration to apply: POST /api/v1/calibration/tag-delay first "
                                     "and wait for state \"done\""};
  pipeline::AntennaDelays changes;
  changes.tags[r->tag] = {r->delay.delta_m, r->delay.sigma_m, "tag-delay job at " + r->point_name, server::os::wall_clock_ms()};
  {
    std::lock_guard lock(mu_);
    store_and_apply(changes);
  }
  json out = delays();
  out["applied"] = {{"tag", r->tag}};
  return out;
}

void ServeDelays::add_metrics(server::api::RestApi& api) {
  api.registry().add([this](obs::Samples& m) {
    static constexpr obs::Metric kDelay = obs::gauge(
        "uwbfuse_antenna_delay_meters", "antenna delay in force, subtracted from the device's ranges (m)", "meters");
    pipeline::AntennaDelays d;
    {
      std::lock_guard lock(mu_);
      d = current_;
    }
    for (const auto& [id, v] : d.anchors)
      m.add(kDelay, v.delta_m, {{"kind", "anchor"}, {"id", id}});
    for (const auto& [id, v] : d.tags)
      m.add(kDelay, v.delta_m, {{"kind", "tag"}, {"id", id}});
  });
}

}  // namespace uwbfuse::cli
