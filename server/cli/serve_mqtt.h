#pragma once
// `serve --mqtt URL [--site NAME]` (or "mqtt" / "site" in the configuration file): the instance's
// MQTT publisher (server/mqtt/), its /metrics lines and its part of /api/v1/health.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "server/api/rest_api.h"
#include "server/cli/args.h"
#include "server/mqtt/mqtt_publisher.h"
#include "server/obs/metric.h"
#include "server/pipeline/live_config.h"

namespace uwbfuse::cli {

struct MqttOptions {
  std::optional<std::string> broker;  // mqtt://...; none: no publishing
  std::string site = "default";
  bool provisional_fixes = false;  // also publish each range epoch's provisional fix
};

// Takes --mqtt and --site from `args`, over the file's "mqtt" and "site"; a bad value is a UsageError.
MqttOptions take_mqtt_options(Args& args, const std::optional<pipeline::LiveConfig>& file);

// The publisher for `options` (null without a broker), not started yet.
std::unique_ptr<server::mqtt::Publisher> make_mqtt(const MqttOptions& options, std::function<nlohmann::json()> sources);
// Starts it, once serve listens: `port` is part of the instance's id (HOSTNAME-PORT).
void start_mqtt(server::mqtt::Publisher& p, std::uint16_t port, const std::string& listen_url);

// health's "mqtt" object.
nlohmann::json mqtt_health(const server::mqtt::Publisher& p);
// The publisher's counters (/metrics uwbfuse_mqtt_*, /health "mqtt").
void collect_mqtt(const server::mqtt::Publisher& p, obs::Samples& s);

}  // namespace uwbfuse::cli
