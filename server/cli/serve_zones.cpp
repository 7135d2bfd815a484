#include "server/cli/serve_zones.h"

#include "server/os/wall_clock.h"
#include "server/api/zone_event_json.h"

namespace uwbfuse::cli {

std::unique_ptr<pipeline::ZoneDetector> make_zone_detector(server::store::Store& store,
                                                           const std::unique_ptr<server::http::HttpServer>& http,
                                                           server::mqtt::Publisher* mqtt) {
  return std::make_unique<pipeline::ZoneDetector>(store.zones(), [&store, &http, mqtt](const zones::ZoneEvent& e) {
    const auto message = std::make_shared<const std::string>(server::api::zone_event_message(e));
    if (http) http->publish_event(e.tag, e.zone, message);
    if (mqtt) mqtt->publish_zone_event(e.zone, *message);
    store.submit_zone_event(e);
  });
}

void wire_zones(server::api::RestApi& api, pipeline::ZoneDetector& detector) {
  api.set_zones_listener([&detector](const zones::ZoneSet& set) { detector.replace(set, server::os::wall_clock_ms()); });
  api.set_zone_occupants([&detector] { return detector.occupants(); });
  api.add_metrics_provider([&detector](server::api::MetricsText& m) {
    const auto c = detector.counters();
    m.counter("uwbfuse_zone_events_total", "zone events decided", static_cast<double>(c.enters), {{"event", "enter"}});
    m.counter("uwbfuse_zone_events_total", "zone events decided", static_cast<double>(c.exits), {{"event", "exit"}});
    m.counter("uwbfuse_zone_fixes_ignored_total", "fused fixes that moved no tag between zones",
              static_cast<double>(c.untrusted_fixes), {{"reason", "quality"}});
    m.counter("uwbfuse_zone_fixes_ignored_total", "fused fixes that moved no tag between zones",
              static_cast<double>(c.untracked_fixes), {{"reason", "untracked_tag"}});
  });
}

}  // namespace uwbfuse::cli
