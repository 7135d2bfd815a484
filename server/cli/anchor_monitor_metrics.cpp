#include "server/cli/anchor_monitor_metrics.h"

#include <cmath>
#include <utility>

namespace uwbfuse::cli {
namespace {

using obs::counter;
using obs::gauge;

constexpr obs::Metric kState = gauge("uwbfuse_anchor_monitor_state",
    "1 for the moved-anchor monitor's current state (no_data, ok, drifting, alarm), 0 for the others.");
constexpr obs::Metric kMoved = gauge("uwbfuse_anchor_moved",
    "1 while the moved-anchor alarm names this anchor (see /api/v1/health anchor_monitor).");
constexpr obs::Metric kDisplacement = gauge("uwbfuse_anchor_displacement_meters",
    "Estimated displacement of the anchor the alarm names, m (0 for the others).", "meters");
constexpr obs::Metric kResidual = gauge("uwbfuse_anchor_pair_residual_meters",
    "Median anchor-to-anchor range minus the surveyed distance minus the common bias, per pair, m.", "meters");
constexpr obs::Metric kDrifting = gauge("uwbfuse_anchor_pair_drifting", "1 while the pair's residual is beyond 3 sigma of its median.");
constexpr obs::Metric kCommonBias = gauge("uwbfuse_anchor_common_bias_meters",
    "The anchors' common range bias the residuals are taken against, m.", "meters", "anchor_monitor/common_bias_m",
    obs::Json::number);
constexpr obs::Metric kReceived = counter("uwbfuse_anchor_ranges_received_total",
    "Anchor-to-anchor ranges given to the moved-anchor monitor.", "anchor_monitor/anchor_ranges/received");
constexpr obs::Metric kUsed = counter("uwbfuse_anchor_ranges_used_total",
    "Anchor-to-anchor ranges the moved-anchor monitor used.", "anchor_monitor/anchor_ranges/used");
constexpr obs::Metric kRejected = counter("uwbfuse_anchor_ranges_rejected_total",
    "Anchor-to-anchor ranges refused: unknown anchor id, the same anchor twice, a bad time or range, more than 1 s "
    "older than the newest.", "anchor_monitor/anchor_ranges/{reason}");
constexpr obs::Metric kAlarms = counter("uwbfuse_anchor_moved_alarms_total", "Moved-anchor alarms raised.",
                                        "anchor_monitor/alarms_raised");

}  // namespace

void add_anchor_monitor_metrics(server::api::RestApi& api, std::function<pipeline::AnchorMonitorSnapshot()> snapshot) {
  api.registry().add([snapshot = std::move(snapshot)](obs::Samples& m) {
    namespace sv = fusion::survey;
    const pipeline::AnchorMonitorSnapshot s = snapshot();
    const sv::MovedAnchorStatus& st = s.status;
    for (const auto state : {sv::MonitorState::NoData, sv::MonitorState::Ok, sv::MonitorState::Drifting, sv::MonitorState::Alarm})
      m.add(kState, st.state == state ? 1 : 0, {{"state", sv::to_string(state)}});
    // Every configured anchor, so an alert on uwbfuse_anchor_moved == 1 sees the step from 0.
    for (std::size_t k = 0; k < s.anchors.size(); ++k) {
      const bool moved = st.alarm.active && st.alarm.anchor == static_cast<int>(k);
      m.add(kMoved, moved ? 1 : 0, {{"anchor", s.anchors[k].id}});
      m.add(kDisplacement, moved ? st.alarm.displacement_m.norm() : 0.0, {{"anchor", s.anchors[k].id}});
    }
    for (const sv::PairStatus& p : st.pairs) {
      if (!std::isfinite(p.residual_m)) continue;  // not judged: too few ranges in its window
      const std::string pair = pipeline::pair_name(s, p);
      m.add(kResidual, p.residual_m, {{"pair", pair}});
      m.add(kDrifting, p.drifting ? 1 : 0, {{"pair", pair}});
    }
    // NaN before the first judged pair: absent from /metrics.
    m.add(kCommonBias, st.common_bias_m);
    const pipeline::AnchorRangeCounters& c = s.counters;
    m.add(kReceived, c.received);
    m.add(kUsed, c.used);
    const std::pair<const char*, std::uint64_t> rejected[] = {{"unknown_anchor", c.unknown_anchor},
                                                              {"same_anchor", c.same_anchor},
                                                              {"bad_value", c.bad_value},
                                                              {"out_of_order", c.out_of_order}};
    for (const auto& [reason, n] : rejected) m.add(kRejected, n, {{"reason", reason}});
    m.add(kAlarms, c.alarms_raised);
  });
}

}  // namespace uwbfuse::cli
