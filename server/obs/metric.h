#pragma once
// One observability model (docs/architecture.md, "Counters and gauges"): every number the server
// reports is declared once, as a `Metric`, by the layer that owns it, with its Prometheus name,
// help and unit and, when /api/v1/health shows it too, the place it takes there. Collections
// (`Samples`) of those declarations are rendered both as /metrics (prometheus_text.h) and as the
// numeric fields of /health (health_json.h), so the two cannot disagree or drift apart.
#include <concepts>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace uwbfuse::obs {

enum class Kind { counter, gauge, histogram };
// How /health writes a value: a whole number, any number (NaN: null), or true/false (value != 0).
enum class Json { integer, number, boolean };

struct Metric {
  Kind kind;
  std::string_view name;  // [a-zA-Z_:][a-zA-Z0-9_:]*; counters end in _total
  std::string_view help;
  std::string_view unit;  // base unit the name carries ("bytes", "seconds", "meters"); "" for counts
  // Where /api/v1/health shows the value, "" for /metrics only: '/'-separated object keys;
  // "{label}" inside a key is replaced by that label's value; "key[field=label]" is the element of
  // the array `key` whose `field` equals the label's value (appended when missing).
  std::string_view health = {};
  Json json = Json::integer;
};

constexpr Metric counter(std::string_view name, std::string_view help, std::string_view health = {}) {
  return {Kind::counter, name, help, "", health, Json::integer};
}
constexpr Metric gauge(std::string_view name, std::string_view help, std::string_view unit = "",
                       std::string_view health = {}, Json json = Json::integer) {
  return {Kind::gauge, name, help, unit, health, json};
}

using Labels = std::vector<std::pair<std::string, std::string>>;

struct Histogram {
  std::vector<double> upper_bounds;       // ascending, without +Inf
  std::vector<std::uint64_t> cumulative;  // observations <= upper_bounds[i]
  double sum = 0;
  std::uint64_t count = 0;                // every observation (the +Inf bucket)
};

struct Sample {
  const Metric* metric;
  Labels labels;
  double value = 0;  // NaN: not known yet (absent from /metrics, null in /health)
  Histogram histogram;  // Kind::histogram only
};

// What one scrape collected, in the order the collectors added it.
class Samples {
 public:
  // `m` must outlive the samples (declare it `inline constexpr` in the owner's header or file).
  void add(const Metric& m, double value, Labels labels = {}) { all_.push_back({&m, std::move(labels), value, {}}); }
  // Counts arrive as the owners keep them (whole numbers); the sample holds them as a double.
  template <std::integral T>
  void add(const Metric& m, T count, Labels labels = {}) {
    add(m, static_cast<double>(count), std::move(labels));
  }
  void add(const Metric& m, Histogram h, Labels labels = {}) {
    all_.push_back({&m, std::move(labels), 0, std::move(h)});
  }
  const std::vector<Sample>& all() const { return all_; }

 private:
  std::vector<Sample> all_;
};

}  // namespace uwbfuse::obs
