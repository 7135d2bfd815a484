#pragma once
// The antenna delays in force (docs/commissioning.md, "Antenna-delay calibration"): a two-way
// range between devices i and j reads long by delta_i + delta_j, each device's share, so the
// fusion stage subtracts delta_anchor + delta_tag from a tag's range and delta_i + delta_j from an
// anchor-to-anchor range. The "antenna_delays" section of the configuration file, the body of
// PUT /api/v1/antenna-delays and a database row per device all carry this.
#include <cstdint>
#include <map>
#include <string>

#include <nlohmann/json_fwd.hpp>

namespace uwbfuse::pipeline {

struct DeviceDelay {
  double delta_m = 0.0;   // m, the device's share of every range it takes part in
  double sigma_m = 0.0;   // m, 1-sigma (0: not known)
  std::string source;     // how it was obtained: "config", "calibrate-delays", "tag-delay job", ...
  std::int64_t updated_ts = 0;  // epoch ms when it was obtained (0: not known)
};

struct AntennaDelays {
  std::map<std::string, DeviceDelay, std::less<>> anchors;  // by anchor id
  std::map<std::string, DeviceDelay, std::less<>> tags;     // by tag id
  bool empty() const { return anchors.empty() && tags.empty(); }
};

// `base` with every device of `over` replaced by over's entry (the database over the file).
AntennaDelays overlay(AntennaDelays base, const AntennaDelays& over);

// {"anchors": {"A0": {"delta_m": 0.031, "sigma_m": 0.004}}, "tags": {"T0": {"ticks": 64}}}: each
// device gives delta_m or ticks (DW1000 time units, 4.69 mm each), or both if they agree to half a
// tick; sigma_m optional. Throws ConfigError naming the field (prefix `field`). `source` is
// stored with every entry the document does not name one for.
AntennaDelays parse_antenna_delays(const nlohmann::json& doc, const std::string& field, const std::string& source);
// The same shape, each device with delta_m, delta_cm, ticks, sigma_m, sigma_cm, sigma_ticks,
// source (and updated_ts when known): what parse_antenna_delays reads back.
nlohmann::json to_json(const AntennaDelays& d);

}  // namespace uwbfuse::pipeline
