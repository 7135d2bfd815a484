// libFuzzer target: the readers of what users write by hand — the live configuration
// (parse_live_config + check_live_config), the noise file of `allan --out-json` and the .calib
// text of `calibrate-imu`. Every input goes through all three. Bad input must be a ConfigError
// (never another exception, a crash or UB); what is accepted must hold up:
//  - a configuration read back from its own to_json is accepted and gives the same document;
//  - every noise density accepted is finite, positive and within the plausibility limits;
//  - a .calib accepted by the units check has scale and misalignment diagonals near 1.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <nlohmann/json.hpp>

#include "server/cli/calibrate_imu_text.h"
#include "server/pipeline/imu_files.h"
#include "server/pipeline/live_config.h"

namespace {

using uwbfuse::pipeline::ConfigError;

[[noreturn]] void violated(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_config: %s: %s\n", what, detail.c_str());
  std::abort();
}

void fuzz_live_config(const nlohmann::json& doc) {
  uwbfuse::pipeline::LiveConfig c;
  try {
    c = uwbfuse::pipeline::parse_live_config(doc, "fuzz.json");
  } catch (const ConfigError&) {
    return;
  }
  bool valid = true;
  try {
    uwbfuse::pipeline::check_live_config(c, "fuzz.json");
  } catch (const ConfigError&) {
    valid = false;
  }
  const nlohmann::json stored = uwbfuse::pipeline::to_json(c);
  uwbfuse::pipeline::LiveConfig again;
  try {
    again = uwbfuse::pipeline::parse_live_config(stored, "stored");
  } catch (const ConfigError& e) {
    violated("to_json of an accepted configuration is refused", e.what());
  }
  if (uwbfuse::pipeline::to_json(again) != stored) violated("round trip changed the configuration", stored.dump());
  if (valid) {
    try {
      uwbfuse::pipeline::check_live_config(again, "stored");
    } catch (const ConfigError& e) {
      violated("a valid configuration is invalid after its round trip", e.what());
    }
  }
}

void fuzz_noise(const nlohmann::json& doc) {
  uwbfuse::fusion::allan::ImuNoise n;
  try {
    n = uwbfuse::pipeline::parse_noise_document(doc, "noise.json");
  } catch (const ConfigError&) {
    return;
  }
  auto check = [](const uwbfuse::fusion::Vec3& v, double max, const char* name) {
    for (int i = 0; i < 3; ++i)
      if (!std::isnan(v[i]) && !(v[i] > 0 && v[i] <= max)) violated("implausible density accepted", name);
  };
  check(n.gyro_white, uwbfuse::pipeline::kMaxGyroWhite, "gyro_white");
  check(n.gyro_bias_rw, uwbfuse::pipeline::kMaxGyroBiasRw, "gyro_bias_rw");
  check(n.accel_white, uwbfuse::pipeline::kMaxAccelWhite, "accel_white");
  check(n.accel_bias_rw, uwbfuse::pipeline::kMaxAccelBiasRw, "accel_bias_rw");
}

void fuzz_calib(const std::string& text) {
  for (const auto triad : {uwbfuse::pipeline::ImuTriad::Accelerometer, uwbfuse::pipeline::ImuTriad::Gyroscope}) {
    uwbfuse::fusion::calibration::TriadCalibration c;
    try {
      c = uwbfuse::pipeline::parse_triad_calibration(text, triad, "x.calib");
    } catch (const ConfigError&) {
      continue;
    }
    for (int i = 0; i < 3; ++i)
      if (!(c.K(i, i) >= uwbfuse::pipeline::kMinScale && c.K(i, i) <= uwbfuse::pipeline::kMaxScale) ||
          !(std::abs(c.T(i, i) - 1) < 0.5))
        violated("a calibration outside the SI limits was accepted", text);
    // What was accepted prints and parses back to the same numbers.
    const auto back = uwbfuse::cli::calib_text::parse_calib(uwbfuse::cli::calib_text::format_calib(c));
    if (!back || back->T != c.T || back->K != c.K || back->B != c.B) violated("format_calib does not round-trip", text);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  fuzz_calib(text);
  const nlohmann::json doc = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return 0;
  fuzz_live_config(doc);
  fuzz_noise(doc);
  return 0;
}
