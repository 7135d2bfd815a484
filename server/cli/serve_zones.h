#pragma once
// serve's zones (docs/api.md, "Zones"): the detector over the stored zone set, its events to the
// store and the stream, and the REST API's hooks and /metrics families.
#include <memory>

#include "server/api/rest_api.h"
#include "server/http/http_server.h"
#include "server/mqtt/mqtt_publisher.h"
#include "server/pipeline/zone_detector.h"
#include "server/store/store.h"

namespace uwbfuse::cli {

// Each event goes to the store, the stream and (with --mqtt) the broker. `http` is read per event
// (it is created after the detector; events before it exist are stored only); `mqtt` may be null.
std::unique_ptr<pipeline::ZoneDetector> make_zone_detector(server::store::Store& store,
                                                           const std::unique_ptr<server::http::HttpServer>& http,
                                                           server::mqtt::Publisher* mqtt);
// PUT /api/v1/zones -> the detector; GET's occupants <- the detector; uwbfuse_zone_* metrics.
void wire_zones(server::api::RestApi& api, pipeline::ZoneDetector& detector);

}  // namespace uwbfuse::cli
