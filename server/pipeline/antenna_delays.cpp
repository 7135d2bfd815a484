#include "server/pipeline/antenna_delays.h"

#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "fusion/survey/antenna_delay.h"
#include "server/pipeline/config_fields.h"

namespace uwbfuse::pipeline {

namespace {

using nlohmann::json;
using config_fields::fail;
using config_fields::Fields;
using fusion::survey::delay_ticks;
using fusion::survey::kDw1000TickMetres;

// A delay beyond 10 m (2,100 ticks) is a unit mistake (mm for m, ps for ticks), not a delay.
constexpr double kMaxDelayM = 10.0;
constexpr double kMaxSigmaM = 1.0;
constexpr std::size_t kMaxDevices = 64;

// Ids as everywhere else in the file: 1..16 printable characters, no spaces.
void check_device_id(const std::string& id, const std::string& field) {
  bool ok = !id.empty() && id.size() <= 16;
  for (const unsigned char c : id) ok = ok && c > 0x20 && c < 0x7f;
  if (!ok) fail(field, "a device id must be 1 to 16 printable characters without spaces");
}

DeviceDelay parse_device(const json& v, const std::string& field, const std::string& source) {
  // The output fields (delta_cm, sigma_ticks, ...) are accepted and ignored so that GET's answer
  // and a written SITE.json read back as they are.
  const Fields f(v, field, {"delta_m", "ticks", "sigma_m", "delta_cm", "sigma_cm", "sigma_ticks", "source", "updated_ts"});
  const double max_ticks = kMaxDelayM / kDw1000TickMetres;
  if (!f.has("delta_m") && !f.has("ticks"))
    fail(field, "give the delay as delta_m (m) or ticks (DW1000 time units, 4.69 mm each), e.g. {\"delta_m\": 0.031}");
  DeviceDelay d;
  if (f.has("delta_m")) {
    d.delta_m = f.number("delta_m", 0, -kMaxDelayM, kMaxDelayM);
    if (f.has("ticks")) {
      const double ticks = f.number("ticks", 0, -max_ticks, max_ticks);
      if (std::abs(ticks - delay_ticks(d.delta_m)) > 0.5)
        fail(f.field("ticks"), "contradicts delta_m: " + json(d.delta_m).dump() + " m is " +
                                   json(std::round(delay_ticks(d.delta_m) * 10) / 10).dump() +
                                   " ticks; give one of the two");
    }
  } else {
    d.delta_m = f.number("ticks", 0, -max_ticks, max_ticks) * kDw1000TickMetres;
  }
  d.sigma_m = f.number("sigma_m", 0.0, 0.0, kMaxSigmaM);
  d.source = f.text("source", source);
  d.updated_ts = f.integer("updated_ts", 0, 0, std::numeric_limits<long>::max());
  return d;
}

void parse_kind(const Fields& top, const std::string& key, std::map<std::string, DeviceDelay, std::less<>>& out,
                const std::string& source) {
  if (!top.has(key)) return;
  const json& v = top.at(key);
  if (!v.is_object())
    fail(top.field(key), "expected an object of device id -> {\"delta_m\": ...}, got " + config_fields::type_name(v));
  if (v.size() > kMaxDevices) fail(top.field(key), "at most " + std::to_string(kMaxDevices) + " devices");
  for (const auto& [id, entry] : v.items()) {
    const std::string field = top.field(key) + "." + id;
    check_device_id(id, field);
    out[id] = parse_device(entry, field, source);
  }
}

json device_json(const DeviceDelay& d) {
  auto round_to = [](double v, double scale) { return std::round(v * scale) / scale + 0.0; };
  json j = {{"delta_m", round_to(d.delta_m, 1e6)},
            {"delta_cm", round_to(d.delta_m * 100, 1e3)},
            {"ticks", round_to(delay_ticks(d.delta_m), 100)},
            {"sigma_m", round_to(d.sigma_m, 1e6)},
            {"sigma_cm", round_to(d.sigma_m * 100, 1e3)},
            {"sigma_ticks", round_to(delay_ticks(d.sigma_m), 100)},
            {"source", d.source}};
  if (d.updated_ts > 0) j["updated_ts"] = d.updated_ts;
  return j;
}

}  // namespace

AntennaDelays overlay(AntennaDelays base, const AntennaDelays& over) {
  for (const auto& [id, d] : over.anchors) base.anchors[id] = d;
  for (const auto& [id, d] : over.tags) base.tags[id] = d;
  return base;
}

AntennaDelays parse_antenna_delays(const json& doc, const std::string& field, const std::string& source) {
  const Fields top(doc, field, {"anchors", "tags"});
  AntennaDelays out;
  parse_kind(top, "anchors", out.anchors, source);
  parse_kind(top, "tags", out.tags, source);
  return out;
}

json to_json(const AntennaDelays& d) {
  json anchors = json::object(), tags = json::object();
  for (const auto& [id, v] : d.anchors) anchors[id] = device_json(v);
  for (const auto& [id, v] : d.tags) tags[id] = device_json(v);
  return {{"anchors", anchors}, {"tags", tags}};
}

}  // namespace uwbfuse::pipeline
