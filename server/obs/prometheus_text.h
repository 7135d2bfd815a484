#pragma once
// Samples as the Prometheus text exposition format, version 0.0.4: each family once with its
// # HELP and # TYPE lines and all its samples together, whatever order the collectors added them
// in; a sample whose value is NaN (not known yet) is left out. A family that /health shows too
// says where in its HELP line: "... (/api/v1/health: storage/written_fixes)".
#include <string>
#include <string_view>

#include "server/obs/metric.h"

namespace uwbfuse::obs {

inline constexpr const char* kPrometheusContentType = "text/plain; version=0.0.4; charset=utf-8";

std::string prometheus_text(const Samples& s);

std::string format_value(double v);                 // shortest round-trip; +Inf, -Inf, NaN
std::string escape_label_value(std::string_view v);  // \\ \" \n
std::string escape_help(std::string_view v);         // \\ \n

}  // namespace uwbfuse::obs
