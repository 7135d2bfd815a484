#pragma once
// The rate file of `uwbfuse allan` (docs/allan.md): 1 to 3 rate columns, optionally after a time
// column, separated by whitespace and/or one comma; `#` starts a comment; one header line of words
// before the data is skipped. Shared by the CLI (a file read line by line) and the server's Allan
// job (an uploaded text), so both accept exactly the same files.
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace uwbfuse::imu {

struct RateTable {
  std::vector<double> time;                // s, when the file has a time column
  std::vector<std::vector<double>> rates;  // one vector per axis
  std::uint64_t bad_lines = 0;             // malformed rows, skipped
  std::uint64_t lines = 0;
  bool header_skipped = false;
};

// Bounds: 50 M rows is 5.8 days at 100 Hz (1.2 GB of doubles for 3 axes).
inline constexpr std::size_t kMaxRateSamples = 50'000'000;

// A malformed row: its 1-based line number and what is wrong with it.
using LineError = std::function<void(std::uint64_t line, const std::string& what)>;

class RateTableReader {
 public:
  // `name` prefixes thrown errors (the file); `on_bad_line` hears every skipped row and
  // `on_header` the line taken as a header.
  RateTableReader(std::string name, bool has_time, LineError on_bad_line, LineError on_header = {});
  // One line without its newline. Throws std::runtime_error when the file cannot be a rate file
  // (the first data row has the wrong number of columns, or too many samples).
  void add_line(std::string_view line);
  // Feeds every line of `text`.
  void add_text(std::string_view text);
  // The table; throws when it holds no data row.
  RateTable finish() &&;

 private:
  std::string name_;
  bool has_time_;
  LineError on_bad_line_, on_header_;
  RateTable t_;
  std::size_t columns_ = 0;
  std::vector<double> fields_;
};

// Sample rate (Hz) from the median time step. Throws when the times do not increase; `warn` hears
// a sentence when steps stray from the median by more than 10 %.
double rate_from_time(const std::vector<double>& time, const std::function<void(const std::string&)>& warn = {});

}  // namespace uwbfuse::imu
