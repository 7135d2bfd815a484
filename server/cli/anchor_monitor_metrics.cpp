#include "server/cli/anchor_monitor_metrics.h"

#include <cmath>
#include <utility>

namespace uwbfuse::cli {

void add_anchor_monitor_metrics(server::api::RestApi& api, std::function<pipeline::AnchorMonitorSnapshot()> snapshot) {
  api.add_metrics_provider([snapshot = std::move(snapshot)](server::api::MetricsText& m) {
    namespace sv = fusion::survey;
    const pipeline::AnchorMonitorSnapshot s = snapshot();
    const sv::MovedAnchorStatus& st = s.status;
    for (const auto state : {sv::MonitorState::NoData, sv::MonitorState::Ok, sv::MonitorState::Drifting, sv::MonitorState::Alarm})
      m.gauge("uwbfuse_anchor_monitor_state",
              "1 for the moved-anchor monitor's current state (no_data, ok, drifting, alarm), 0 for the others.",
              st.state == state ? 1 : 0, {{"state", sv::to_string(state)}});
    // Every configured anchor, so an alert on uwbfuse_anchor_moved == 1 sees the step from 0.
    for (std::size_t k = 0; k < s.anchors.size(); ++k) {
      const bool moved = st.alarm.active && st.alarm.anchor == static_cast<int>(k);
      m.gauge("uwbfuse_anchor_moved", "1 while the moved-anchor alarm names this anchor (see /api/v1/health anchor_monitor).",
              moved ? 1 : 0, {{"anchor", s.anchors[k].id}});
      m.gauge("uwbfuse_anchor_displacement_meters", "Estimated displacement of the anchor the alarm names, m (0 for the others).",
              moved ? st.alarm.displacement_m.norm() : 0.0, {{"anchor", s.anchors[k].id}});
    }
    for (const sv::PairStatus& p : st.pairs) {
      if (!std::isfinite(p.residual_m)) continue;  // not judged: too few ranges in its window
      const std::string pair = pipeline::pair_name(s, p);
      m.gauge("uwbfuse_anchor_pair_residual_meters",
              "Median anchor-to-anchor range minus the surveyed distance minus the common bias, per pair, m.", p.residual_m,
              {{"pair", pair}});
      m.gauge("uwbfuse_anchor_pair_drifting", "1 while the pair's residual is beyond 3 sigma of its median.", p.drifting ? 1 : 0,
              {{"pair", pair}});
    }
    if (std::isfinite(st.common_bias_m))
      m.gauge("uwbfuse_anchor_common_bias_meters", "The anchors' common range bias the residuals are taken against, m.",
              st.common_bias_m);
    const pipeline::AnchorRangeCounters& c = s.counters;
    m.counter("uwbfuse_anchor_ranges_received_total", "Anchor-to-anchor ranges given to the moved-anchor monitor.",
              static_cast<double>(c.received));
    m.counter("uwbfuse_anchor_ranges_used_total", "Anchor-to-anchor ranges the moved-anchor monitor used.",
              static_cast<double>(c.used));
    const std::pair<const char*, std::uint64_t> rejected[] = {{"unknown_anchor", c.unknown_anchor},
                                                              {"same_anchor", c.same_anchor},
                                                              {"bad_value", c.bad_value},
                                                              {"out_of_order", c.out_of_order}};
    for (const auto& [reason, n] : rejected)
      m.counter("uwbfuse_anchor_ranges_rejected_total",
                "Anchor-to-anchor ranges refused: unknown anchor id, the same anchor twice, a bad time or range, "
                "more than 1 s older than the newest.",
                static_cast<double>(n), {{"reason", reason}});
    m.counter("uwbfuse_anchor_moved_alarms_total", "Moved-anchor alarms raised.", static_cast<double>(c.alarms_raised));
  });
}

}  // namespace uwbfuse::cli
