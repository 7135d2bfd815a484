#include "server/cli/serve_mqtt.h"

#include <unistd.h>

#include <cstdio>

#include "drivers/transport/transport_spec.h"
#include "server/obs/health_json.h"

namespace uwbfuse::cli {

MqttOptions take_mqtt_options(Args& args, const std::optional<pipeline::LiveConfig>& file) {
  MqttOptions o;
  if (file && file->mqtt) o.broker = file->mqtt;
  if (file && file->site) o.site = *file->site;
  if (const auto b = args.take("mqtt")) o.broker = *b;
  if (const auto s = args.take("site")) o.site = *s;
  o.provisional_fixes = args.take_flag("provisional-fixes") || (file && file->provisional_fixes);
  if (o.provisional_fixes && !o.broker)
    throw UsageError("--provisional-fixes: provisional fixes are published on MQTT only; give --mqtt (or \"mqtt\" in the configuration)");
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

namespace {

constexpr obs::Metric kConnected = obs::gauge("uwbfuse_mqtt_connected", "1 while the MQTT publisher is connected to its broker", "", "mqtt/connected", obs::Json::boolean);
constexpr obs::Metric kConnects = obs::counter("uwbfuse_mqtt_connects_total", "MQTT publisher connections made (the first and every reconnection)", "mqtt/connects");
constexpr obs::Metric kFixesPublished = obs::counter("uwbfuse_mqtt_fixes_published_total", "fixes published on uwbfuse/SITE/tags/TAG/fix", "mqtt/fixes_published");
constexpr obs::Metric kStatusesPublished = obs::counter("uwbfuse_mqtt_statuses_published_total", "source statuses published (retained)", "mqtt/statuses_published");
constexpr obs::Metric kZoneEventsPublished = obs::counter("uwbfuse_mqtt_zone_events_published_total", "zone events published on uwbfuse/SITE/zones/ZONE/events", "mqtt/zone_events_published");
constexpr obs::Metric kZoneEventsDropped = obs::counter("uwbfuse_mqtt_zone_events_dropped_total", "zone events not published (broker away, backlog, topic)", "mqtt/zone_events_dropped");
constexpr obs::Metric kFixesDropped = obs::counter("uwbfuse_mqtt_fixes_dropped_total", "fixes not published", "mqtt/dropped_{reason}");

}  // namespace

nlohmann::json mqtt_health(const server::mqtt::Publisher& p) {
  const auto c = p.counters();
  nlohmann::json h = {{"site", p.site()},
                      {"instance_topic", p.instance_topic()},
                      {"last_error", c.last_error.empty() ? nlohmann::json(nullptr) : nlohmann::json(c.last_error)}};
  obs::Samples s;
  collect_mqtt(p, s);
  nlohmann::json doc = {{"mqtt", std::move(h)}};
  obs::put_health(doc, s);
  return doc["mqtt"];
}

void collect_mqtt(const server::mqtt::Publisher& p, obs::Samples& s) {
  const auto c = p.counters();
  s.add(kConnected, c.connected ? 1 : 0);
  s.add(kConnects, c.connects);
  s.add(kFixesPublished, c.fixes_published);
  s.add(kStatusesPublished, c.statuses_published);
  s.add(kZoneEventsPublished, c.zone_events_published);
  s.add(kZoneEventsDropped, c.zone_events_dropped);
  s.add(kFixesDropped, c.dropped_disconnected, {{"reason", "disconnected"}});
  s.add(kFixesDropped, c.dropped_backlog, {{"reason", "backlog"}});
  s.add(kFixesDropped, c.dropped_topic, {{"reason", "topic"}});
}

}  // namespace uwbfuse::cli
