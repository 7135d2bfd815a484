#include "server/store/store.h"

#include <cmath>

#include "server/os/wall_clock.h"

namespace uwbfuse::server::store {

void Store::submit(FixRecord fix) {
  if (!std::isfinite(fix.t)) return reject("fix with non-finite t rejected (tag " + fix.tag + ")");
  enqueue(std::move(fix));
}

void Store::submit_measurement(std::int64_t run, double t, std::string kind, std::string tag, std::string line) {
  if (!std::isfinite(t)) return reject("measurement with non-finite t rejected");
  if (line.size() > kMaxMeasurementLine) return reject("measurement line longer than 64 KiB rejected");
  enqueue(MeasurementRow{run, t, os::wall_clock_ms(), std::move(kind), std::move(tag), std::move(line)});
}

void Store::submit_zone_event(zones::ZoneEvent event) {
  if (!std::isfinite(event.t)) return reject("zone event with non-finite t rejected (tag " + event.tag + ")");
  enqueue(std::move(event));
}

}  // namespace uwbfuse::server::store
