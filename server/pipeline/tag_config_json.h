#pragma once
// One tag's effective estimator settings as JSON: what `serve` logs at start and stores with the
// run ("estimator" in runs.config), and what `replay` prints. Every field of fusion::TagConfig
// and of its nested configs is listed, so a run can be repeated and two runs compared; a field
// added to TagConfig must be added here too (this is the one file).
//
// Key names are the struct's field names with their unit appended (docs/configuration.md,
// "The effective estimator configuration"): _m, _s, _deg, _rad, _m_per_s, _m_per_s2,
// _rad_per_s, _m_per_sqrt_s, _m2_per_s3, ...; a key without a unit suffix is a count, a flag, a
// name or a dimensionless number (a chi-square gate, a factor). A NaN (an unset value, e.g.
// tag_height_m) is null.
#include <nlohmann/json.hpp>

#include "fusion/engine/tag_config.h"

namespace uwbfuse::pipeline {

nlohmann::json tag_config_json(const fusion::TagConfig& c);

}  // namespace uwbfuse::pipeline
