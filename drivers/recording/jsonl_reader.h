#pragma once
// Streaming reader of the JSON Lines recording format (docs/recording-format.md). Fed arbitrary
// chunks; keeps one line (at most max_line bytes) and one pending range group, nothing else.
// Consecutive `range` lines with the same t and tag become one RangeReport, emitted when the
// group closes (a different line, a full group, a repeated anchor, a pause in the input after a
// whole line, or finish()).
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "drivers/measurement.h"

namespace uwbfuse::drivers {

struct JsonlError {
  std::uint64_t line = 0;   // 1-based line number in the input
  std::string message;
};
using JsonlErrorSink = std::function<void(const JsonlError&)>;

class JsonlReader final : public Parser {
 public:
  static constexpr std::size_t kDefaultMaxLine = 64 * 1024;

  explicit JsonlReader(JsonlErrorSink on_error = {}, std::size_t max_line = kDefaultMaxLine);
  ~JsonlReader() override;

  void feed(const std::uint8_t* data, std::size_t size, const MeasurementSink& sink) override;
  // End of input: parses a last line that has no newline and emits the pending range group.
  void finish(const MeasurementSink& sink);
  // A pause after a burst of lines (a gateway's message): the pending range group goes out now
  // rather than with the next message, up to a batch period later. Mid-line, the rest of the
  // line is still to come, so nothing is emitted.
  void input_paused(const MeasurementSink& sink) override;

  const ParserCounters& counters() const override { return counters_; }
  const char* name() const override { return "jsonl"; }

  std::uint64_t lines() const { return line_no_; }
  std::uint64_t malformed() const { return counters_.bad_frames; }
  const JsonlError& last_error() const { return last_error_; }

 private:
  struct Fields;
  void end_line(std::string_view line, const MeasurementSink& sink);
  void parse_line(std::string_view line, const MeasurementSink& sink);
  void malformed(std::string message);
  void emit(const Measurement& m, const MeasurementSink& sink);
  void flush_group(const MeasurementSink& sink);

  JsonlErrorSink on_error_;
  std::size_t max_line_;
  std::string line_;          // capacity max_line_, reserved once
  bool overflow_ = false;
  std::uint64_t line_no_ = 0;
  bool have_group_ = false;
  RangeReport group_;
  std::unique_ptr<Fields> fields_;   // reused per line: fixed-size buffers, no allocation
  ParserCounters counters_;
  JsonlError last_error_;
};

// Convenience: stream a whole file through a reader in 64 KiB chunks. Returns false (with a
// message) only if the file cannot be opened or read; bad lines go to on_error.
bool read_jsonl_file(const std::string& path, const MeasurementSink& sink, JsonlReader& reader,
                     std::string* error = nullptr);

}  // namespace uwbfuse::drivers
