#include "server/log/logger.h"

#include <chrono>
#include <ctime>
#include <nlohmann/json.hpp>

namespace uwbfuse::log {
namespace {

// UTC, millisecond resolution, ISO 8601: sortable and unambiguous across hosts.
std::string utc_now() {
  const auto now = std::chrono::system_clock::now();
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count();
  const std::time_t secs = static_cast<std::time_t>(ms / 1000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[64];  // room for any int the compiler imagines, so no truncation warning
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms % 1000));
  return buf;
}

// Text values with spaces, quotes, '=' or control characters are quoted (JSON string rules), so a
// line always splits back into its fields.
void append_text_value(std::string& out, std::string_view v) {
  bool plain = !v.empty();
  for (const unsigned char c : v)
    if (c <= ' ' || c == '"' || c == '=' || c == '\\' || c >= 0x7f) plain = false;
  if (plain) {
    out += v;
    return;
  }
  out += nlohmann::json(std::string(v)).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace

std::optional<Level> parse_level(std::string_view s) {
  if (s == "debug") return Level::debug;
  if (s == "info") return Level::info;
  if (s == "warn") return Level::warn;
  if (s == "error") return Level::error;
  if (s == "off") return Level::off;
  return std::nullopt;
}

std::optional<Format> parse_format(std::string_view s) {
  if (s == "text") return Format::text;
  if (s == "json") return Format::json;
  return std::nullopt;
}

const char* to_string(Level level) {
  switch (level) {
    case Level::debug: return "debug";
    case Level::info: return "info";
    case Level::warn: return "warn";
    case Level::error: return "error";
    case Level::off: return "off";
  }
  return "?";
}

Logger::Logger() = default;

void Logger::configure(Level level, Format format) {
  level_.store(static_cast<int>(level), std::memory_order_relaxed);
  format_.store(static_cast<int>(format), std::memory_order_relaxed);
}

void Logger::set_sink(Sink sink) {
  std::lock_guard lock(mutex_);
  sink_ = std::move(sink);
}

std::string Logger::format_line(Level level, std::string_view event, std::initializer_list<Field> fields) const {
  if (static_cast<Format>(format_.load(std::memory_order_relaxed)) == Format::json) {
    nlohmann::ordered_json j;
    j["ts"] = utc_now();
    j["level"] = to_string(level);
    j["event"] = std::string(event);
    for (const auto& [k, v] : fields) j[std::string(k)] = std::string(v);
    return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  }
  std::string out = utc_now();
  out += ' ';
  out += to_string(level);
  out += ' ';
  out += event;
  for (const auto& [k, v] : fields) {
    out += ' ';
    out += k;
    out += '=';
    append_text_value(out, v);
  }
  return out;
}

void Logger::log(Level level, std::string_view event, std::initializer_list<Field> fields) {
  if (!enabled(level) || level == Level::off) return;
  const std::string line = format_line(level, event, fields);
  std::lock_guard lock(mutex_);
  if (sink_) {
    sink_(line);
    return;
  }
  std::fprintf(stderr, "%s\n", line.c_str());
  std::fflush(stderr);
}

Logger& logger() {
  static Logger instance;
  return instance;
}

}  // namespace uwbfuse::log
