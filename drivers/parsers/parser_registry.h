#pragma once
// Creates a parser by the name a config file uses ("trek1000", "dwm1001", "sc-ahrs-100d2",
// "witmotion", "raw-twr", "jsonl") and says how to put its times on the run clock.
#include <array>
#include <cstddef>
#include <memory>
#include <string>
#include <string_view>

#include "drivers/measurement.h"
#include "drivers/parsers/raw_twr_parser.h"
#include "drivers/recording/jsonl_reader.h"

namespace uwbfuse::drivers {

// What the `t` a parser emits is on.
enum class TimeBase {
  DeviceClock,   // the device's own clock: map with a ClockAligner (wrap period below)
  Arrival,       // no device time (t = NaN): the pipeline stamps the arrival time
  RunClock,      // already on the run clock (recordings); on a live transport, the sender's own
                 // clock, kept as it is and aligned only for when each message happened (LiveSource)
};

struct ParserInfo {
  std::string_view name;
  std::string_view summary;
  TimeBase time;
  double wrap_period_s;    // DeviceClock: period of the device clock, s (0 = never wraps)
  bool may_emit_nan_time;  // some messages may still carry t = NaN (stamp those on arrival)
};

struct ParserOptions {
  std::string tag = "T0";              // tag id for devices that do not name it (IMUs, DWM1001)
  TwrDistanceFunction twr_distance;    // raw-twr: required (ToF from timestamps, fusion/twr/)
  JsonlErrorSink jsonl_errors;         // jsonl: where malformed lines are reported
  std::size_t jsonl_max_line = JsonlReader::kDefaultMaxLine;
};

inline constexpr std::size_t kParserCount = 6;
const std::array<ParserInfo, kParserCount>& parser_infos();
const ParserInfo* find_parser_info(std::string_view name);   // nullptr if unknown

// nullptr (and a message in *error) for an unknown name or missing required option.
// A JsonlReader comes back as a Parser: call finish() on it (dynamic_cast) at end of input.
std::unique_ptr<Parser> make_parser(std::string_view name, const ParserOptions& options = {},
                                    std::string* error = nullptr);

}  // namespace uwbfuse::drivers
