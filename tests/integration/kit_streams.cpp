#include "kit_streams.h"

#include <cmath>

namespace uwbfuse::test {

KitStreams paper_kit_streams(double span_s, const drivers::sim::PaperDevicesConfig& config) {
  namespace sim = uwbfuse::drivers::sim;
  sim::PaperDevices devices(config);
  KitStreams out;
  out.uwb_message_latency_s = devices.uwb_message_latency();
  out.imu_message_latency_s = devices.imu_message_latency();
  sim::DeviceEvent ev;
  while (devices.next(ev) && ev.t < span_s) {
    Chunk c{ev.t, std::string(reinterpret_cast<const char*>(ev.bytes.data()), static_cast<std::size_t>(ev.size))};
    if (ev.kind == sim::DeviceEvent::Kind::UwbBytes) out.uwb.push_back(std::move(c));
    else if (ev.kind == sim::DeviceEvent::Kind::ImuBytes) out.imu.push_back(std::move(c));
  }
  return out;
}

std::uint32_t continued_clock_ms(double last_s, double since_s) {
  constexpr double kAheadS = 0.2;  // covers making the streams and starting the kit
  return static_cast<std::uint32_t>(std::lround((last_s + since_s + kAheadS) * 1000.0));
}

}  // namespace uwbfuse::test
