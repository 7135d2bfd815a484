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
  api.registry().add([&detector](obs::Samples& m) {
    static constexpr obs::Metric kEvents = obs::counter("uwbfuse_zone_events_total", "zone events decided");
    static constexpr obs::Metric kIgnored =
        obs::counter("uwbfuse_zone_fixes_ignored_total", "fused fixes that moved no tag between zones");
    const auto c = detector.counters();
    m.add(kEvents, c.enters, {{"event", "enter"}});
    m.add(kEvents, c.exits, {{"event", "exit"}});
    m.add(kIgnored, c.untrusted_fixes, {{"reason", "quality"}});
    m.add(kIgnored, c.untracked_fixes, {{"reason", "untracked_tag"}});
  });
}

}  // namespace uwbfuse::cli
