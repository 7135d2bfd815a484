#pragma once
// Shared pieces of the transport tests: bounded waits, the real TREK1000 capture, reference
// parses of the same bytes, odd-sized chunking.
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "drivers/measurement.h"
#include "server/pipeline/measurement_queue.h"

namespace uwbfuse::test {

// Polls `done` every 10 ms until it is true or `timeout` passes; returns its last value.
bool wait_until(const std::function<bool()>& done, std::chrono::milliseconds timeout);

// The capture's bytes, or nullopt when the shared datasets are not there.
std::optional<std::string> trek1000_capture();
std::string trek1000_capture_path();

// What the parser of that name makes of `bytes` fed in one piece (times on the device clock).
std::vector<drivers::Measurement> reference_parse(const std::string& parser, const std::string& bytes,
                                                  const std::string& tag = "T0");

// The counters of that parser after `bytes` (bad frames, ignored lines, ...).
drivers::ParserCounters reference_counters(const std::string& parser, const std::string& bytes);

// Calls `write` with consecutive pieces of `bytes` of sizes 7, 13, 1, 29, 64, 3, 7, ...
void in_odd_chunks(const std::string& bytes, const std::function<void(const char*, std::size_t)>& write);

// Pops up to `n` measurements, waiting at most `timeout` overall.
std::vector<drivers::Measurement> pop_n(pipeline::MeasurementQueue& q, std::size_t n, std::chrono::milliseconds timeout);

// The range values (tag, raw, anchor, d in mm) of the range reports among `ms`, in order: what
// must survive any transport unchanged (times are re-based by the clock alignment).
std::vector<std::string> range_signature(const std::vector<drivers::Measurement>& ms);

}  // namespace uwbfuse::test
