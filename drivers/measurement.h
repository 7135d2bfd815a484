#pragma once
// What parsers produce and the pipeline consumes: device-level measurements with string ids.
// Times are seconds on the *device's* clock when a parser emits them (see each parser) and on the
// run's clock after time alignment or when read from a recording. Short ids ("T0", "A2") fit the
// small-string buffer, so no heap allocation per message.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <variant>

#include "fusion/types/measurements.h"

namespace uwbfuse::drivers {

using fusion::Vec3;
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct AnchorRange {
  std::string anchor;   // "A0".."A7"
  double d = 0.0;       // metres
  double rssi = kNaN;     // dBm, total received power, when the device reports it
  double fp_rssi = kNaN;  // dBm, first-path power, when the device reports it (rssi - fp_rssi: NLOS)
};

// One tag's ranges of one epoch (a TREK1000 `mc`/`mr` line, a DWM1001 `lec` line, a run of
// recording `range` lines with the same t and tag).
struct RangeReport {
  double t = 0.0;
  std::string tag;      // "T0"
  bool raw = false;     // TREK1000 `mr`: not bias-corrected
  int n = 0;
  std::array<AnchorRange, fusion::kMaxAnchors> ranges{};
};

// Anchor-to-anchor ranges (TREK1000 `ma`, recording `anchor_range` lines): the input of the
// anchor self-survey and of the moved-anchor monitor (docs/commissioning.md).
struct InterAnchorRange {
  double t = 0.0;
  std::string from, to;
  double d = 0.0;
};

struct ImuReport {
  double t = 0.0;
  std::string tag;
  Vec3 acc = Vec3::Zero();    // specific force, m/s^2, body frame
  Vec3 gyro = Vec3::Zero();   // rad/s, body frame
};

struct AnchorPosition {
  std::string id;
  Vec3 p = Vec3::Zero();      // metres, anchors' frame
};

struct TruthPosition {
  double t = 0.0;
  std::string tag;
  Vec3 p = Vec3::Zero();
};

using Measurement = std::variant<RangeReport, InterAnchorRange, ImuReport, AnchorPosition, TruthPosition>;

// Parsers call this once per complete measurement. Set once, called many times.
using MeasurementSink = std::function<void(const Measurement&)>;

// What every parser counts, exposed in /api/v1/health.
struct ParserCounters {
  std::uint64_t bytes = 0;        // bytes fed
  std::uint64_t messages = 0;     // measurements emitted
  std::uint64_t bad_frames = 0;   // checksum / syntax failures (dropped)
  std::uint64_t ignored = 0;      // well-formed but not used (e.g. TREK1000 `me`, command replies)
  std::uint64_t resyncs = 0;      // times the parser had to skip bytes to find a frame start
};

// A parser is a small state machine fed arbitrary chunks: it never assumes a read returns a whole
// line or frame, and never allocates per byte.
class Parser {
 public:
  virtual ~Parser() = default;
  virtual void feed(const std::uint8_t* data, std::size_t size, const MeasurementSink& sink) = 0;
  // The input went quiet after the bytes fed so far (a live transport's read found nothing for a
  // short gap): a parser that holds a message open for what may follow it may emit it now.
  virtual void input_paused(const MeasurementSink& /*sink*/) {}
  virtual const ParserCounters& counters() const = 0;
  virtual const char* name() const = 0;
};

}  // namespace uwbfuse::drivers
