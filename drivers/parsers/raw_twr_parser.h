#pragma once
// Parser for raw DW1000 two-way-ranging timestamps, one exchange per line, so the time of flight
// is computed by fusion from the timestamps instead of trusted from the firmware:
//   twr,<tag>,<anchor>,<poll_tx>,<poll_rx>,<resp_tx>,<resp_rx>[,<final_tx>,<final_rx>]
//      [,rxdiag,<prf MHz>,<fp_ampl1>,<fp_ampl2>,<fp_ampl3>,<cir_pwr>,<rxpacc>]
// Timestamps are DW1000 device-time ticks (40 bits, 1 tick = 1 / (128 * 499.2 MHz) = 15.65 ps),
// decimal or 0x-prefixed hex. poll_tx, resp_rx, final_tx are on the initiator's clock (the device
// that sent the poll), poll_rx, resp_tx, final_rx on the responder's. The distance comes from a
// function given at construction (the ToF code of fusion/twr/): this parser does no ranging math.
// The optional tail is the logging chip's receive diagnostics of the exchange (dwt_rxdiag_t,
// PRF 16 or 64): from it the report's rssi and fp_rssi (dBm, dw1000_rx_power.h).
// Output: one RangeReport per exchange, t = poll_tx in seconds of the initiator's clock (wraps
// every 2^40 ticks = 17.2 s). Format and counters: docs/devices.md.
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string_view>

#include "drivers/measurement.h"
#include "drivers/parsers/dw1000_rx_power.h"
#include "drivers/parsers/text_lines.h"

namespace uwbfuse::drivers {

namespace dw1000 {
inline constexpr double kTickHz = 128.0 * 499.2e6;        // 63.8976 GHz
inline constexpr std::uint64_t kTimestampModulo = 1ull << 40;
inline constexpr double kWrapPeriodS = static_cast<double>(kTimestampModulo) / kTickHz;   // 17.2074 s
}  // namespace dw1000

struct RawTwrTimestamps {
  std::uint64_t poll_tx = 0, poll_rx = 0, resp_tx = 0, resp_rx = 0;   // ticks, < 2^40
  bool has_final = false;                                            // double-sided exchange
  std::uint64_t final_tx = 0, final_rx = 0;
};

// Distance in metres from one exchange's timestamps; NaN (or any non-finite value) rejects it.
using TwrDistanceFunction = std::function<double(const RawTwrTimestamps&)>;

class RawTwrParser final : public Parser {
 public:
  static constexpr std::size_t kMaxLine = 200;     // a full line with 0x hex and diagnostics is < 160
  static constexpr std::size_t kMaxIdLength = 15;  // tag / anchor ids: [A-Za-z0-9_-], 1..15

  explicit RawTwrParser(TwrDistanceFunction distance);

  void feed(const std::uint8_t* data, std::size_t size, const MeasurementSink& sink) override;
  const ParserCounters& counters() const override { return counters_; }
  const char* name() const override { return "raw-twr"; }

  // Exchanges whose distance function returned a non-finite value (also in bad_frames).
  std::uint64_t rejected() const { return rejected_; }
  std::uint64_t overlong_lines() const { return lines_.overlong(); }   // also in bad_frames

 private:
  void classify_line(std::string_view line, const MeasurementSink& sink);
  bool parse_exchange(std::string_view seg, const MeasurementSink& sink);

  TwrDistanceFunction distance_;
  LineAssembler<kMaxLine> lines_;
  ParserCounters counters_;
  std::uint64_t rejected_ = 0;
};

}  // namespace uwbfuse::drivers
