// `uwbfuse calibrate-delays`: the devices' antenna delays from a recording (docs/commissioning.md,
// "Antenna-delay calibration"): (a) every anchor's, from the anchor-to-anchor ranges over the
// configured layout (fusion::survey::calibrate_anchor_delays, APS014 style); (b) with --tag and
// --at, that tag's, from its ranges while it stood on the point (--from/--to, s), or with
// --stops on every reference stop of the recording's truth (fusion/survey/reference_stops.h), with
// the residual bias per anchor. Writes the configuration with its "antenna_delays" added or updated.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fusion/survey/antenna_delay.h"
#include "fusion/survey/reference_stops.h"
#include "server/cli/anchor_range_input.h"
#include "server/cli/args.h"
#include "server/cli/commands.h"
#include "server/cli/version.h"
#include "server/pipeline/antenna_delays.h"
#include "server/pipeline/delay_report.h"
#include "server/pipeline/live_config.h"

namespace uwbfuse::cli {

namespace {

namespace fs = std::filesystem;
namespace survey = fusion::survey;
using json = nlohmann::ordered_json;
using fusion::survey::delay_ticks;

constexpr int kExitNotDetermined = 3;  // as `uwbfuse survey`: a verdict, nothing written
constexpr double kMaxTime = 1e9;       // s, --from / --to
constexpr std::size_t kMaxStopRanges = 4096;  // per anchor and stop, as the live calibration keeps

void print_row(const std::string& kind, const std::string& id, const survey::DelayEstimate& d, const std::string& note) {
  std::printf("  %-6s %-16s %+9.2f %+9.2f %8.2f %8.2f  %s\n", kind.c_str(), id.c_str(), d.delta_m * 100, delay_ticks(d.delta_m),
              d.sigma_m * 100, delay_ticks(d.sigma_m), note.c_str());
}

json device_entry(const survey::DelayEstimate& d, const std::string& source) {
  return {{"delta_m", round_to(d.delta_m, 5)},
          {"ticks", round_to(delay_ticks(d.delta_m), 2)},
          {"sigma_m", round_to(d.sigma_m, 5)},
          {"source", source}};
}

}  // namespace

int run_calibrate_delays(std::vector<std::string> argv) {
  Args args(std::move(argv));
  const std::string in_spec = args.take_required("in");
  const std::string config_path = args.take_required("config");
  const std::string out_path = args.take_required("out");
  const std::optional<std::string> tag = args.take("tag");
  const auto at = args.take_triple("at", 10000.0);
  const double from = args.take_double("from", -kMaxTime, -kMaxTime, kMaxTime);
  const double to = args.take_double("to", kMaxTime, -kMaxTime, kMaxTime);
  const bool stops = args.take_flag("stops");
  args.finish();
  if (at && stops) throw UsageError("give --at (the point the tag stood on) or --stops (the recording's truth), not both");
  if (tag.has_value() != (at.has_value() || stops))
    throw UsageError("--tag goes with --at X,Y,Z (m, the point it stood on) or --stops (the stops of its truth lines)");
  if (to <= from) throw UsageError("--to must be after --from (seconds on the recording's clock)");
  check_output_folder(out_path);

  // The configuration: its anchors are the known layout; written back with antenna_delays.
  pipeline::LiveConfig site;
  json doc;
  try {
    site = pipeline::load_live_config(config_path);
    std::ifstream in(config_path, std::ios::binary);
    doc = json::parse(in);
  } catch (const pipeline::ConfigError& e) {
    throw UsageError(e.what());
  }
  std::map<std::string, int> anchor_index;
  std::vector<fusion::Vec3> positions;
  std::vector<std::string> ids;
  for (const auto& a : site.anchors) {
    anchor_index[a.id] = static_cast<int>(ids.size());
    ids.push_back(a.id);
    positions.push_back(a.p);
  }

  const auto [parser, path] = parse_anchor_range_input(in_spec, "calibrate-delays");
  Collected c("calibrate-delays");
  std::vector<std::vector<double>> tag_ranges(ids.size());
  std::uint64_t tag_epochs = 0, tag_unknown_anchor = 0;
  // --stops: the tag's ranges since the stretch being watched began, (t, d) per anchor, bounded.
  survey::ReferenceStopDetector detector;
  std::vector<std::vector<std::pair<double, double>>> watched(ids.size());
  std::uint64_t stop_ranges_dropped = 0;
  struct FoundStop {
    survey::ReferenceStop stop;
    std::vector<std::vector<double>> ranges;  // per anchor, m
  };
  std::vector<FoundStop> found_stops;  // solved after the anchors' delays are known
  auto keep_stop = [&](const survey::ReferenceStop& s) {
    FoundStop found{s, std::vector<std::vector<double>>(ids.size())};
    for (std::size_t k = 0; k < ids.size(); ++k)
      for (const auto& [t, d] : watched[k])
        if (t >= s.t0 && t <= s.t1) found.ranges[k].push_back(d);
    found_stops.push_back(std::move(found));
  };
  c.other = [&](const drivers::Measurement& m) {
    if (const auto* truth = std::get_if<drivers::TruthPosition>(&m); truth && stops && truth->tag == *tag &&
                                                                      truth->t >= from && truth->t <= to) {
      const double since = detector.watching_since();
      if (const auto left = detector.add(truth->t, truth->p)) keep_stop(*left);
      // A new stretch began: only its ranges may still become a stop's.
      if (const double t0 = detector.watching_since(); t0 != since)
        for (auto& w : watched) std::erase_if(w, [t0](const auto& td) { return td.first < t0; });
      return;
    }
    const auto* r = std::get_if<drivers::RangeReport>(&m);
    if (!r || !tag || r->tag != *tag || r->raw || r->t < from || r->t > to) {
      ++c.ignored;
      return;
    }
    if (stops && !detector.watching(r->t)) return;
    ++tag_epochs;
    for (int i = 0; i < r->n; ++i) {
      const auto it = anchor_index.find(r->ranges[i].anchor);
      if (it == anchor_index.end()) {
        ++tag_unknown_anchor;
        continue;
      }
      const auto k = static_cast<std::size_t>(it->second);
      if (!stops) {
        tag_ranges[k].push_back(r->ranges[i].d);
      } else if (watched[k].size() < kMaxStopRanges) {
        watched[k].emplace_back(r->t, r->ranges[i].d);
      } else {
        ++stop_ranges_dropped;
      }
    }
  };
  if (parser == "trek1000") {
    if (tag) throw UsageError("--tag needs a recording (the tag's ranges with their times), not a TREK1000 anchor capture");
    read_trek1000(path, c);
  } else {
    read_recording(path, c);
  }
  if (stops)
    if (const auto last = detector.finish()) keep_stop(*last);
  std::printf("calibrate-delays: %s: %llu lines read: %llu anchor-to-anchor ranges", in_spec.c_str(),
              static_cast<unsigned long long>(c.lines), static_cast<unsigned long long>(c.ranges));
  if (tag) {
    std::printf(", %llu range epochs of %s", static_cast<unsigned long long>(tag_epochs), tag->c_str());
    if (from > -kMaxTime || to < kMaxTime) std::printf(" from %g to %g s", from, to);  // else: the whole recording
  }
  std::printf(", %llu lines skipped\n", static_cast<unsigned long long>(c.skipped));

  // (a) The anchors, over the configured layout: only anchors the configuration places.
  pipeline::AntennaDelays existing = site.antenna_delays;
  std::vector<double> anchor_delta(ids.size(), 0.0);
  for (std::size_t k = 0; k < ids.size(); ++k)
    if (const auto it = existing.anchors.find(ids[k]); it != existing.anchors.end()) anchor_delta[k] = it->second.delta_m;
  json anchors_out = json::object(), tags_out = json::object();
  const std::string made_by = std::string("uwbfuse calibrate-delays ") + kVersion + ", " + utc_now();
  bool any = false, good = true;
  std::printf("  %-6s %-16s %9s %9s %8s %8s  %s\n", "kind", "id", "delay cm", "ticks", "1-sig cm", "1-sig tk", "");
  if (c.ranges > 0) {
    survey::SurveyInput input;
    std::vector<int> config_of;  // survey index -> configuration index
    const survey::SurveyInput all = c.samples.take_input({});
    for (const auto& id : all.ids) {
      if (!anchor_index.count(id)) {
        std::printf("calibrate-delays: anchor %s has anchor-to-anchor ranges but no position in %s: its pairs are not used\n",
                    id.c_str(), config_path.c_str());
        continue;
      }
      config_of.push_back(anchor_index[id]);
      input.ids.push_back(id);
    }
    std::map<std::string, int> survey_index;
    for (std::size_t k = 0; k < input.ids.size(); ++k) survey_index[input.ids[k]] = static_cast<int>(k);
    std::vector<fusion::Vec3> layout;
    for (const int k : config_of) layout.push_back(positions[static_cast<std::size_t>(k)]);
    for (const auto& pair : all.pairs) {
      const auto a = survey_index.find(all.ids[static_cast<std::size_t>(pair.i)]);
      const auto b = survey_index.find(all.ids[static_cast<std::size_t>(pair.j)]);
      if (a == survey_index.end() || b == survey_index.end()) continue;
      input.pairs.push_back({std::min(a->second, b->second), std::max(a->second, b->second), pair.d});
    }
    input.height.assign(input.ids.size(), std::nullopt);
    const survey::AnchorDelayResult r = survey::calibrate_anchor_delays(input, layout);
    const pipeline::DelayVerdict v = pipeline::anchor_delays_verdict(r, input.ids);
    good = good && v.good;
    if (r.ok) {
      any = true;
      for (std::size_t k = 0; k < input.ids.size() && k < r.anchor.size(); ++k) {
        anchor_delta[static_cast<std::size_t>(config_of[k])] = r.anchor[k].delta_m;
        print_row("anchor", input.ids[k], r.anchor[k], "");
        anchors_out[input.ids[k]] = device_entry(r.anchor[k], made_by);
      }
    }
    std::printf("calibrate-delays: anchors: %s\n", v.words.c_str());
  } else {
    std::printf("calibrate-delays: anchors: no anchor-to-anchor ranges in %s: the anchors keep the delays of %s\n",
                path.c_str(), config_path.c_str());
  }

  // (b') The tag on each reference stop of its truth; the stops' delays combined by their sigmas.
  if (stops) {
    const survey::ReferenceStopConfig sc;
    std::printf("calibrate-delays: tag %s: %zu reference stops in its truth (still within %.0f cm for %.0f s or more)%s\n",
                tag->c_str(), found_stops.size(), sc.radius_m * 100, sc.min_duration_s,
                stop_ranges_dropped ? (", " + std::to_string(stop_ranges_dropped) + " ranges over the per-stop cap not used").c_str() : "");
    double sw = 0, swx = 0, swxx = 0;
    int used = 0;
    for (std::size_t i = 0; i < found_stops.size(); ++i) {
      const survey::ReferenceStop& s = found_stops[i].stop;
      const survey::TagDelayResult r = survey::calibrate_tag_delay(s.p, positions, anchor_delta, found_stops[i].ranges);
      char what[160];
      std::snprintf(what, sizeof what, "stop %zu, %.1f-%.1f s at (%.3f, %.3f, %.3f) m", i + 1, s.t0, s.t1, s.p.x(), s.p.y(), s.p.z());
      if (!r.ok) {
        std::printf("  %-6s %-16s %s: %s\n", "", "", what, r.verdict.c_str());
        continue;
      }
      print_row("stop", *tag, r.tag, what);
      const double w = 1.0 / std::max(r.tag.sigma_m * r.tag.sigma_m, 1e-12);
      sw += w;
      swx += w * r.tag.delta_m;
      swxx += w * r.tag.delta_m * r.tag.delta_m;
      ++used;
    }
    if (used > 0) {
      survey::DelayEstimate combined;
      combined.delta_m = swx / sw;
      // The stops' scatter widens the sigma when it exceeds what their own sigmas say.
      const double chi2 = swxx - sw * combined.delta_m * combined.delta_m;
      const double scale = used > 1 ? std::max(1.0, chi2 / (used - 1)) : 1.0;
      combined.sigma_m = std::sqrt(scale / sw);
      any = true;
      print_row("tag", *tag, combined, "over " + std::to_string(used) + " stops");
      tags_out[*tag] = device_entry(combined, made_by + " over " + std::to_string(used) + " reference stops");
      std::printf("calibrate-delays: tag: %s's delay from %d reference stops\n", tag->c_str(), used);
    } else {
      good = false;
      std::printf("calibrate-delays: tag: no reference stop of %s gave a delay: it needs the tag still (truth within %.0f cm) "
                  "for %.0f s with ranges to three or more anchors; or give the point with --at and the time with --from/--to\n",
                  tag->c_str(), sc.radius_m * 100, sc.min_duration_s);
    }
  }

  // (b) The tag on its point, with the anchors' delays just found (or the configuration's).
  if (tag && at) {
    const fusion::Vec3 point((*at)[0], (*at)[1], (*at)[2]);
    const survey::TagDelayResult r = survey::calibrate_tag_delay(point, positions, anchor_delta, tag_ranges);
    const pipeline::DelayVerdict v = pipeline::tag_delay_verdict(*tag, r, ids);
    good = good && v.good;
    if (r.ok) {
      any = true;
      print_row("tag", *tag, r.tag, "");
      for (std::size_t k = 0; k < ids.size(); ++k)
        if (r.count[k] >= survey::SurveyOptions{}.min_samples)
          std::printf("  %-6s %-16s residual bias %+7.2f cm over %d ranges\n", "", ("to " + ids[k]).c_str(),
                      r.residual_bias_m[k] * 100, r.count[k]);
      char where[96];
      std::snprintf(where, sizeof where, " at (%g, %g, %g) m", point.x(), point.y(), point.z());
      tags_out[*tag] = device_entry(r.tag, made_by + where);
    }
    std::printf("calibrate-delays: tag: %s\n", v.words.c_str());
  }
  if (!any) {
    std::printf("calibrate-delays: nothing determined; nothing written to %s (exit status %d)\n", out_path.c_str(),
                kExitNotDetermined);
    return kExitNotDetermined;
  }

  // The configuration as it was, with antenna_delays merged in (devices not calibrated now keep theirs).
  json& section = doc["antenna_delays"];
  if (!section.is_object()) section = json::object();
  for (auto [kind, values] : {std::pair<const char*, json*>{"anchors", &anchors_out}, {"tags", &tags_out}})
    for (const auto& [id, entry] : values->items()) section[kind][id] = entry;
  try {  // what is written must read back
    pipeline::parse_live_config(nlohmann::json::parse(doc.dump()), out_path);
  } catch (const pipeline::ConfigError& e) {
    throw std::runtime_error(std::string("the written configuration would not load (a bug: please report it): ") + e.what());
  }
  write_file_atomically(out_path, doc.dump(2) + '\n');
  std::printf("calibrate-delays: wrote %s%s: `uwbfuse serve --config %s` applies the delays\n", out_path.c_str(),
              good ? "" : " (with the warnings above)", out_path.c_str());
  return 0;
}

}  // namespace uwbfuse::cli
