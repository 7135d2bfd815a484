#include "server/pipeline/anchor_monitor_report.h"

#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

namespace uwbfuse::pipeline {

namespace {

using nlohmann::json;
namespace sv = fusion::survey;

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

std::string metres(double v, bool sign) {
  char buf[32];
  std::snprintf(buf, sizeof buf, sign ? "%+.2f m" : "%.2f m", v);
  return buf;
}

constexpr int kPairsInText = 4;

}  // namespace

AnchorMonitorSnapshot snapshot_anchor_monitor(const FusionStage& stage) {
  const sv::MovedAnchorMonitor& m = stage.anchor_monitor();
  return {m.anchors(), m.config(), m.status(), stage.anchor_range_counters()};
}

std::string pair_name(const AnchorMonitorSnapshot& s, const sv::PairStatus& p, int first) {
  const int a = first == p.j ? p.j : p.i, b = first == p.j ? p.i : p.j;
  return s.anchors[static_cast<std::size_t>(a)].id + "-" + s.anchors[static_cast<std::size_t>(b)].id;
}

std::string moved_anchor_alarm_text(const AnchorMonitorSnapshot& s) {
  const sv::MovedAnchorAlarm& a = s.status.alarm;
  if (!a.active) return "";
  // The pairs that show it: the moved anchor's drifting pairs, largest first (its largest ones
  // while the alarm waits to clear, when none drifts any more).
  std::string pairs;
  int drifting = 0;
  for (const int p : a.pairs) drifting += s.status.pairs[static_cast<std::size_t>(p)].drifting;
  int listed = 0;
  for (const int p : a.pairs) {
    const sv::PairStatus& ps = s.status.pairs[static_cast<std::size_t>(p)];
    if (listed >= kPairsInText || (drifting > 0 && !ps.drifting)) continue;
    pairs += (pairs.empty() ? "" : ", ") + pair_name(s, ps, a.anchor) + " " + metres(ps.residual_m, true);
    ++listed;
  }
  std::string text;
  if (a.anchor < 0) {
    text = "anchor-to-anchor ranges have drifted from the surveyed geometry for more than " +
           std::to_string(static_cast<int>(s.config.hold_s)) + " s";
  } else {
    const std::string& id = s.anchors[static_cast<std::size_t>(a.anchor)].id;
    const std::string by = metres(a.displacement_m.norm(), false);
    text = a.ambiguous ? "an anchor appears to have moved, most likely " + id + " by " + by +
                             " (the anchor ranges cannot rule out another one)"
                       : "anchor " + id + " appears to have moved by " + by;
  }
  if (!pairs.empty()) text += " (pairs " + pairs + ")";
  return text + "; re-survey the site (docs/commissioning.md)";
}

json anchor_monitor_health(const AnchorMonitorSnapshot& s) {
  const sv::MovedAnchorStatus& st = s.status;
  const sv::MovedAnchorAlarm& a = st.alarm;
  json moved = nullptr;
  if (a.active && a.anchor >= 0) {
    moved = {{"id", s.anchors[static_cast<std::size_t>(a.anchor)].id},
             {"displacement_m", {a.displacement_m.x(), a.displacement_m.y(), a.displacement_m.z()}},
             {"distance_m", a.displacement_m.norm()},
             {"explained", a.explained},
             {"ambiguous", a.ambiguous},
             {"raised_t_s", number_or_null(a.raised_t)}};
  }
  json pairs = json::array();
  for (const sv::PairStatus& p : st.pairs) {
    if (p.samples == 0) continue;  // never ranged (out of reach) or not in the window
    pairs.push_back({{"pair", pair_name(s, p)},
                     {"surveyed_m", p.surveyed_m},
                     {"samples", p.samples},
                     {"residual_m", number_or_null(p.residual_m)},
                     {"sigma_m", number_or_null(p.sigma_m)},
                     {"drifting", p.drifting},
                     {"drifting_for_s", p.drifting_for_s}});
  }
  const std::string text = moved_anchor_alarm_text(s);
  return {{"state", sv::to_string(st.state)},
          {"alarm", text.empty() ? json(nullptr) : json(text)},
          {"moved_anchor", moved},
          {"t_s", number_or_null(st.t)},
          {"bias_estimated", st.bias_estimated},
          {"judged_pairs", st.judged_pairs},
          {"settings", {{"sigma_m", s.config.sigma_m}, {"sigma_floor_m", s.config.sigma_floor_m},
                        {"threshold_sigmas", s.config.threshold_sigmas}, {"hold_s", s.config.hold_s},
                        {"clear_s", s.config.clear_s}, {"window_s", s.config.window_s}}},
          {"pairs", pairs}};
}

}  // namespace uwbfuse::pipeline
