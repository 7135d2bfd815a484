// The zone detector's cost per fused fix (server/pipeline/zone_detector.h) at the cap of 64
// zones: octagons 1 m across on an 8 x 8 grid, 100 tags wandering over it at 10 Hz (so events do
// happen). Every fix tests every zone, the worst case the fusion thread pays.
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench/bench_registry.h"
#include "fusion/sim/random.h"
#include "server/pipeline/zone_detector.h"

namespace {

using namespace uwbfuse;

uwbfuse::bench::Result zone_detector() {
  zones::ZoneSet set;
  set.dwell_s = 1.0;
  for (int gx = 0; gx < 8; ++gx)
    for (int gy = 0; gy < 8; ++gy) {
      zones::Zone z{"z" + std::to_string(gx) + "_" + std::to_string(gy), "zone", {}, std::nullopt, std::nullopt};
      for (int k = 0; k < 8; ++k) {
        const double a = k * M_PI / 4;
        z.polygon.push_back({gx * 1.5 + 0.5 + 0.5 * std::cos(a), gy * 1.5 + 0.5 + 0.5 * std::sin(a)});
      }
      set.zones.push_back(std::move(z));
    }
  std::uint64_t events = 0;
  pipeline::ZoneDetector det(set, [&](const zones::ZoneEvent&) { ++events; });
  constexpr int kTags = 100, kSteps = 200;
  fusion::sim::Rng rng(5);
  std::vector<server::FixRecord> fixes;
  for (int tag = 0; tag < kTags; ++tag) {
    double x = 12 * rng.uniform(), y = 12 * rng.uniform();
    for (int s = 0; s < kSteps; ++s) {
      x += 0.05 * rng.normal();
      y += 0.05 * rng.normal();
      server::FixRecord r;
      r.run_id = 1;
      r.tag = "T" + std::to_string(tag);
      r.source = fusion::FixSource::Fused;
      r.p = {x, y, 0.3};
      r.t = 0.1 * s;
      fixes.push_back(std::move(r));
    }
  }
  // Time order: step-major, as the fusion thread hands them over.
  std::vector<const server::FixRecord*> order;
  for (int s = 0; s < kSteps; ++s)
    for (int tag = 0; tag < kTags; ++tag) order.push_back(&fixes[static_cast<std::size_t>(tag * kSteps + s)]);
  const double seconds = uwbfuse::bench::best_of(5, [&] {
    for (const auto* f : order) det.on_fix(*f);
  });
  if (events == 0) throw std::runtime_error("the wandering tags made no zone event");
  return {"zone_detector_fixes_per_s", static_cast<double>(order.size()) / seconds, "fixes/s (64 zones)"};
}

const bool registered = uwbfuse::bench::add("zone_detector_fixes_per_s", zone_detector);

}  // namespace
