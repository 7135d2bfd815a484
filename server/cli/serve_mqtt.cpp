#include "server/cli/serve_mqtt.h"

#include <unistd.h>

#include <cstdio>

#include "drivers/transport/transport_spec.h"

namespace uwbfuse::cli {

MqttOptions take_mqtt_options(Args& args, const std::optional<pipeline::LiveConfig>& file) {
  MqttOptions o;
  if (file && file->mqtt) o.broker = file->mqtt;
  if (file && file->site) o.site = *file->site;
  if (const auto b = args.take("mqtt")) o.broker = *b;
  if (const auto s = args.take("site")) o.site = *s;
  if (o.broker) {
    try {
      drivers::transport::parse_mqtt_broker(*o.broker);
    } catch (const drivers::transport::TransportError& e) {
      throw UsageError(std::string("--mqtt: ") + e.what());
    }
  }
  if (const std::string why = pipeline::site_name_problem(o.site); !why.empty()) throw UsageError("--site: " + why);
  return o;
}

std::unique_ptr<server::mqtt::Publisher> make_mqtt(const MqttOptions& options, std::function<nlohmann::json()> sources) {
  if (!options.broker) return nullptr;
  server::mqtt::PublisherOptions p;
  p.broker = drivers::transport::parse_mqtt_broker(*options.broker);
  p.site = options.site;
  p.sources = std::move(sources);
  return std::make_unique<server::mqtt::Publisher>(std::move(p));
}

void start_mqtt(server::mqtt::Publisher& p, std::uint16_t port, const std::string& listen_url) {
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0 || host[0] == '\0') std::snprintf(host, sizeof host, "uwbfuse");
  // One topic level.
  std::string id = std::string(host) + "-" + std::to_string(port);
  for (char& c : id)
    if (c == '/' || c == '+' || c == '#') c = '_';
  p.start(id, {{"version", UWBFUSE_VERSION}, {"listen", listen_url}, {"pid", static_cast<long long>(::getpid())}});
}

nlohmann::json mqtt_health(const server::mqtt::Publisher& p) {
  const auto c = p.counters();
  return {{"connected", c.connected},
          {"site", p.site()},
          {"instance_topic", p.instance_topic()},
          {"connects", c.connects},
          {"fixes_published", c.fixes_published},
          {"statuses_published", c.statuses_published},
          {"zone_events_published", c.zone_events_published},
          {"zone_events_dropped", c.zone_events_dropped},
          {"dropped_disconnected", c.dropped_disconnected},
          {"dropped_backlog", c.dropped_backlog},
          {"dropped_topic", c.dropped_topic},
          {"last_error", c.last_error.empty() ? nlohmann::json(nullptr) : nlohmann::json(c.last_error)}};
}

void add_mqtt_metrics(server::api::RestApi& api, const server::mqtt::Publisher& p) {
  api.add_metrics_provider([&p](server::api::MetricsText& m) {
    const auto c = p.counters();
    m.gauge("uwbfuse_mqtt_connected", "1 while the MQTT publisher is connected to its broker", c.connected ? 1 : 0);
    m.counter("uwbfuse_mqtt_connects_total", "MQTT publisher connections made (the first and every reconnection)",
              static_cast<double>(c.connects));
    m.counter("uwbfuse_mqtt_fixes_published_total", "fixes published on uwbfuse/SITE/tags/TAG/fix",
              static_cast<double>(c.fixes_published));
    m.counter("uwbfuse_mqtt_statuses_published_total", "source statuses published (retained)",
              static_cast<double>(c.statuses_published));
    m.counter("uwbfuse_mqtt_zone_events_published_total", "zone events published on uwbfuse/SITE/zones/ZONE/events",
              static_cast<double>(c.zone_events_published));
    m.counter("uwbfuse_mqtt_zone_events_dropped_total", "zone events not published (broker away, backlog, topic)",
              static_cast<double>(c.zone_events_dropped));
    m.counter("uwbfuse_mqtt_fixes_dropped_total", "fixes not published", static_cast<double>(c.dropped_disconnected),
              {{"reason", "disconnected"}});
    m.counter("uwbfuse_mqtt_fixes_dropped_total", "fixes not published", static_cast<double>(c.dropped_backlog),
              {{"reason", "backlog"}});
    m.counter("uwbfuse_mqtt_fixes_dropped_total", "fixes not published", static_cast<double>(c.dropped_topic),
              {{"reason", "topic"}});
  });
}

}  // namespace uwbfuse::cli
