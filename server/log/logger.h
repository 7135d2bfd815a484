#pragma once
// Structured log lines with levels, for operators: one line per event, as text
// (`2026-12-13T03:30:00.123Z warn rate_limited remote=10.0.0.7 path=/api/v1/fixes`) or as JSON lines
// (`{"ts":"...","level":"warn","event":"rate_limited","remote":"10.0.0.7",...}`). Events below the
// configured level cost one atomic load. Thread-safe; each line is written whole.
#include <atomic>
#include <cstdio>
#include <functional>
#include <initializer_list>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

namespace uwbfuse::log {

enum class Level { debug = 0, info = 1, warn = 2, error = 3, off = 4 };
enum class Format { text, json };

// "debug" | "info" | "warn" | "error" | "off"; nullopt for anything else.
std::optional<Level> parse_level(std::string_view s);
// "text" | "json"; nullopt for anything else.
std::optional<Format> parse_format(std::string_view s);
const char* to_string(Level level);

using Field = std::pair<std::string_view, std::string_view>;

class Logger {
 public:
  // Lines go to `sink` (one call per line, without the newline); the default writes to stderr.
  using Sink = std::function<void(std::string_view line)>;

  Logger();
  void configure(Level level, Format format);
  void set_sink(Sink sink);  // nullptr: back to stderr

  bool enabled(Level level) const { return static_cast<int>(level) >= level_.load(std::memory_order_relaxed); }
  // `event` is a short snake_case name ("connection_refused"); fields are key=value pairs.
  void log(Level level, std::string_view event, std::initializer_list<Field> fields = {});

  // The line log() would write (no level check); for the sink and the tests.
  std::string format_line(Level level, std::string_view event, std::initializer_list<Field> fields) const;

 private:
  std::atomic<int> level_{static_cast<int>(Level::info)};
  std::atomic<int> format_{static_cast<int>(Format::text)};
  std::mutex mutex_;
  Sink sink_;
};

// The process's logger (`serve --log-level/--log-format` configure it).
Logger& logger();

inline void debug(std::string_view event, std::initializer_list<Field> f = {}) {
  if (logger().enabled(Level::debug)) logger().log(Level::debug, event, f);
}
inline void info(std::string_view event, std::initializer_list<Field> f = {}) {
  if (logger().enabled(Level::info)) logger().log(Level::info, event, f);
}
inline void warn(std::string_view event, std::initializer_list<Field> f = {}) {
  if (logger().enabled(Level::warn)) logger().log(Level::warn, event, f);
}
inline void error(std::string_view event, std::initializer_list<Field> f = {}) {
  if (logger().enabled(Level::error)) logger().log(Level::error, event, f);
}

}  // namespace uwbfuse::log
