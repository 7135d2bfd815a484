#pragma once
// The moved-anchor monitor's families in /metrics (docs/api.md, "GET /metrics").
#include <functional>

#include "server/api/rest_api.h"
#include "server/pipeline/anchor_monitor_report.h"

namespace uwbfuse::cli {

// `snapshot` is called once per scrape, from a REST worker.
void add_anchor_monitor_metrics(server::api::RestApi& api, std::function<pipeline::AnchorMonitorSnapshot()> snapshot);

}  // namespace uwbfuse::cli
