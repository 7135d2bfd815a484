#pragma once
// The moved-anchor monitor as the server shows it (docs/api.md, "anchor_monitor" in health; the
// uwbfuse_anchor_* families in /metrics; docs/commissioning.md): a copy of its state taken on the
// fusion thread, so the HTTP threads read it without touching the engine.
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "fusion/survey/moved_anchor_monitor.h"
#include "server/pipeline/fusion_stage.h"

namespace uwbfuse::pipeline {

struct AnchorMonitorSnapshot {
  std::vector<fusion::survey::MonitoredAnchor> anchors;
  fusion::survey::MovedAnchorConfig config;
  fusion::survey::MovedAnchorStatus status;
  AnchorRangeCounters counters;  // over the run
};

AnchorMonitorSnapshot snapshot_anchor_monitor(const FusionStage& stage);

// "A0-A2" (the lower index first), or with `first` first ("A2-A0").
std::string pair_name(const AnchorMonitorSnapshot& s, const fusion::survey::PairStatus& p, int first = -1);
// The alarm as one sentence, e.g. "anchor A2 appears to have moved by 0.31 m (pairs A2-A0 +0.29 m,
// A2-A1 +0.27 m); re-survey the site (docs/commissioning.md)"; empty while there is none.
std::string moved_anchor_alarm_text(const AnchorMonitorSnapshot& s);
// health's "anchor_monitor" object, without its numbers the registry writes (common_bias_m,
// alarms_raised, anchor_ranges: server/cli/anchor_monitor_metrics.cpp).
nlohmann::json anchor_monitor_health(const AnchorMonitorSnapshot& s);

}  // namespace uwbfuse::pipeline
