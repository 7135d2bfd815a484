#pragma once
// Each tag's estimator as /metrics (uwbfuse_engine_*{tag}) and /health ("engines") show it: what
// its engines counted over the run, the range offset c with its sigma, and the per-anchor biases,
// from the tracking snapshot the run thread publishes (tracking_report.h).
#include "server/obs/metric.h"
#include "server/pipeline/tracking_report.h"

namespace uwbfuse::pipeline {

// At most kMaxTrackedTags tags, like the tag list.
void collect_engines(const TrackingSnapshot& s, obs::Samples& m);

}  // namespace uwbfuse::pipeline
