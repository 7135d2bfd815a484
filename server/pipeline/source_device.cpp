#include "server/pipeline/source_device.h"

#include "server/log/logger.h"

#include <cmath>
#include <cstdio>

#include "drivers/parsers/dwm1001_commands.h"
#include "drivers/parsers/sc_ahrs_commands.h"
#include "fusion/twr/time_of_flight.h"

namespace uwbfuse::pipeline {

namespace {

// raw-twr lines carry the four (or six) DW1000 timestamps; the distance is fusion's Eq. 3
// (single-sided) or the asymmetric double-sided formula, never the firmware's.
double twr_distance(const drivers::RawTwrTimestamps& ts) {
  using namespace fusion::twr;
  const auto as_i64 = [](std::uint64_t v) { return static_cast<std::int64_t>(v); };
  if (ts.has_final) {
    const DsTwrIntervals iv = ds_twr_intervals(
        {as_i64(ts.poll_tx), as_i64(ts.poll_rx), as_i64(ts.resp_tx), as_i64(ts.resp_rx), as_i64(ts.final_tx),
         as_i64(ts.final_rx)},
        TimestampWidth::Bits40);
    return ds_twr_tof_seconds(iv) * kSpeedOfLightAir;
  }
  const SsTwrIntervals iv =
      ss_twr_intervals({as_i64(ts.poll_tx), as_i64(ts.poll_rx), as_i64(ts.resp_tx), as_i64(ts.resp_rx)}, TimestampWidth::Bits40);
  return ss_twr_distance_m(iv);
}

template <std::size_t N>
std::vector<std::uint8_t> bytes_of(const std::array<std::uint8_t, N>& a) {
  return {a.begin(), a.end()};
}

std::vector<std::uint8_t> bytes_of(std::string_view s) { return {s.begin(), s.end()}; }

}  // namespace

std::unique_ptr<drivers::Parser> make_source_parser(const SourceConfig& s) {
  drivers::ParserOptions options;
  options.tag = s.tag;
  options.twr_distance = twr_distance;
  const std::string name = s.name;
  options.jsonl_errors = [name](const drivers::JsonlError& e) {
    // Bounded by the parser's own counting; a source that sends nonsense is visible in health.
    static thread_local int reported = 0;
    if (reported++ < 20)
      log::warn("source_parse_error", {{"source", name}, {"line", std::to_string(e.line)}, {"error", e.message}});
  };
  std::string error;
  auto parser = drivers::make_parser(s.parser, options, &error);
  if (!parser) throw ConfigError("source " + s.name + ": " + error);
  return parser;
}

const drivers::ParserInfo& source_parser_info(const SourceConfig& s) {
  const drivers::ParserInfo* info = drivers::find_parser_info(s.parser);
  if (!info) throw ConfigError("source " + s.name + ": unknown parser \"" + s.parser + "\"");
  return *info;
}

ConnectPlan connect_plan(const SourceConfig& s) {
  ConnectPlan plan;
  if (s.parser == "sc-ahrs-100d2") {
    if (s.rate_hz > 0) plan.steps.push_back({bytes_of(drivers::sc_ahrs::set_rate_command(static_cast<std::uint8_t>(s.rate_hz))), 50});
    plan.steps.push_back({bytes_of(drivers::sc_ahrs::start_output_command()), 0});
  } else if (s.parser == "dwm1001") {
    // `lec` is a toggle that survives host reconnects: only start it if the tag is silent.
    plan.listen_first_ms = 1500;
    for (const auto& step : drivers::dwm1001::start_lec_steps()) plan.steps.push_back({bytes_of(step.bytes), step.wait_after_ms});
  }
  return plan;
}

}  // namespace uwbfuse::pipeline
