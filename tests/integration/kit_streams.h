#pragma once
// The simulated kit's device byte streams (drivers/sim/paper_devices.h) as the live-source
// integration tests feed them to `uwbfuse serve`: the TREK1000 anchor's and the SC-AHRS-100D2's
// USB chunks, each with the run-clock time its last byte arrives.
#include <cstdint>
#include <string>
#include <vector>

#include "drivers/sim/paper_devices.h"

namespace uwbfuse::test {

struct Chunk {
  double t = 0;  // run-clock arrival of the chunk's last byte, s
  std::string bytes;
};

struct KitStreams {
  std::vector<Chunk> uwb, imu;
  double uwb_message_latency_s = 0;  // the sources' min_latency_s (PaperDevices::*_message_latency)
  double imu_message_latency_s = 0;
};

// The first `span_s` seconds of the reference experiment.
KitStreams paper_kit_streams(double span_s, const drivers::sim::PaperDevicesConfig& config = {});

// The anchor's clock (ms since power-on) at scenario t = 0 for a kit that starts now and whose
// anchor read `last_s` (device seconds) `since_s` ago: its clock carries on, a little ahead. The
// server's clock alignment takes a clock that lags as latency for as long as it remembers the
// earlier, faster messages (its window), so a lagging clock would make the kit's lines late.
std::uint32_t continued_clock_ms(double last_s, double since_s);

}  // namespace uwbfuse::test
