#pragma once
// The numeric fields of /api/v1/health from the same samples /metrics is rendered from: each
// sample whose Metric names a health path is written there (Metric::health), on top of the
// non-numeric fields (names, states, messages) the owners put in the document.
#include <nlohmann/json.hpp>

#include "server/obs/metric.h"

namespace uwbfuse::obs {

// Writes every sample with a health path into `doc` (objects and array elements made as needed).
// Throws std::invalid_argument for a path that names a label the sample does not carry.
void put_health(nlohmann::json& doc, const Samples& s);

}  // namespace uwbfuse::obs
