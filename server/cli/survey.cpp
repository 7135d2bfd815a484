// `uwbfuse survey`: the anchors' layout from their own anchor-to-anchor ranges (a recording's
// `anchor_range` lines, or a TREK1000 capture's `ma` lines), written as a configuration file that
// `serve --config` reads (docs/commissioning.md, "Surveying the anchors"). The solver is
// fusion/survey/anchor_survey.h; this file reads the input, reports what it skipped, prints the
// summary and writes the file.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fusion/survey/anchor_survey.h"
#include "fusion/survey/pair_statistics.h"
#include "fusion/survey/survey_collector.h"
#include "server/cli/anchor_range_input.h"
#include "server/cli/args.h"
#include "server/cli/commands.h"
#include "server/cli/version.h"

namespace uwbfuse::cli {

namespace {

namespace fs = std::filesystem;
namespace survey = fusion::survey;
using json = nlohmann::ordered_json;  // keys in the order written: id, x, y, z, sigma

// Exit status when the ranges do not determine the layout (a verdict, nothing written).
constexpr int kExitNotDetermined = 3;
constexpr double kMaxHeight = 1000.0;  // m: --height

// Every `--height ID=Z` (Args takes each option once; this one repeats), removed from argv.
std::vector<std::string> take_heights(std::vector<std::string>& argv) {
  std::vector<std::string> values, rest;
  for (std::size_t i = 0; i < argv.size(); ++i) {
    if (argv[i] == "--height") {
      if (i + 1 >= argv.size() || argv[i + 1].rfind("--", 0) == 0)
        throw UsageError("--height needs ID=Z, the anchor's height in m (e.g. --height A0=2.45)");
      values.push_back(argv[++i]);
    } else if (argv[i].rfind("--height=", 0) == 0) {
      values.push_back(argv[i].substr(9));
    } else {
      rest.push_back(argv[i]);
    }
  }
  argv = std::move(rest);
  return values;
}

std::map<std::string, double> parse_heights(const std::vector<std::string>& texts) {
  std::map<std::string, double> out;
  for (const auto& text : texts) {
    const auto eq = text.find('=');
    double z = 0;
    const char* const end = text.data() + text.size();
    bool ok = eq != std::string::npos && eq > 0 && eq + 1 < text.size();
    if (ok) {
      const auto [p, ec] = std::from_chars(text.data() + eq + 1, end, z);
      ok = ec == std::errc() && p == end && std::abs(z) <= kMaxHeight;
    }
    if (!ok)
      throw UsageError("--height " + text + ": expected ID=Z, an anchor id and its height in m from -1000 to 1000 " +
                       "(e.g. --height A0=2.45)");
    const std::string id = text.substr(0, eq);
    if (!out.emplace(id, z).second) throw UsageError("--height: anchor " + id + " given twice");
  }
  return out;
}

// The pairs, largest |residual| first; without a solution (fitted = false) only their statistics.
void print_pairs(const std::vector<std::string>& ids, std::vector<survey::PairResult> pairs, std::size_t max_rows,
                 bool fitted = true) {
  if (fitted)
    std::stable_sort(pairs.begin(), pairs.end(), [](const auto& a, const auto& b) {
      if (a.used != b.used) return a.used;
      return std::abs(a.residual_m) > std::abs(b.residual_m);
    });
  std::printf("  %-17s %6s %11s %11s %13s %10s %7s\n", "pair", "count", "median (m)", "fitted (m)", "residual (m)",
              "sigma (m)", "weight");
  for (std::size_t k = 0; k < pairs.size() && k < max_rows; ++k) {
    const auto& p = pairs[k];
    if (!fitted)
      std::printf("  %-17s %6d %11.4f %11s %13s %10.4f %7s%s\n", survey::pair_name(ids, p.i, p.j).c_str(), p.count, p.median_m, "-",
                  "-", p.sigma_m, "-", p.used ? "" : "  not used (too few samples)");
    else if (p.used)
      std::printf("  %-17s %6d %11.4f %11.4f %+13.4f %10.4f %7.2f%s\n", survey::pair_name(ids, p.i, p.j).c_str(), p.count,
                  p.median_m, p.fitted_m, p.residual_m, p.sigma_m, p.weight, p.weight < 0.5 ? "  down-weighted" : "");
    else
      std::printf("  %-17s %6d %11.4f %11s %13s %10s %7s  not used (too few samples)\n", survey::pair_name(ids, p.i, p.j).c_str(),
                  p.count, p.median_m, "-", "-", "-", "-");
  }
  if (pairs.size() > max_rows) std::printf("  ... %zu more in the output file's survey.pairs\n", pairs.size() - max_rows);
}

}  // namespace

int run_survey(std::vector<std::string> argv) {
  const std::map<std::string, double> heights = parse_heights(take_heights(argv));
  Args args(std::move(argv));
  const std::string in_spec = args.take_required("in");
  const std::string out_path = args.take_required("out");
  const bool no_bias = args.take_flag("no-bias");
  args.finish();

  check_output_folder(out_path);  // before a long input is read

  const auto [parser, path] = parse_anchor_range_input(in_spec, "the survey");
  {
    std::error_code ec;
    if (fs::exists(out_path, ec) && fs::equivalent(out_path, path, ec))
      throw UsageError("--out " + out_path + " is the input (--in): choose another file for the site configuration");
  }

  Collected c("survey");
  if (parser == "trek1000")
    read_trek1000(path, c);
  else
    read_recording(path, c);

  std::printf("survey: %s: %llu lines read: %llu anchor-to-anchor ranges, %llu anchor lines, %llu lines ignored (%s)",
              in_spec.c_str(), static_cast<unsigned long long>(c.lines), static_cast<unsigned long long>(c.ranges),
              static_cast<unsigned long long>(c.anchor_lines), static_cast<unsigned long long>(c.ignored),
              c.ignored_what.c_str());
  if (c.skipped > 0) {
    std::printf(", %llu line%s skipped (", static_cast<unsigned long long>(c.skipped), c.skipped == 1 ? "" : "s");
    bool first = true;
    for (const auto& [why, n] : c.skipped_why) {
      std::printf("%s%llu %s", first ? "" : ", ", static_cast<unsigned long long>(n), why.c_str());
      first = false;
    }
    if (c.skipped > kMaxReportedErrors)
      std::printf("; the first %d are listed on stderr)", kMaxReportedErrors);
    else
      std::printf("; listed on stderr)");
  }
  std::printf("\n");

  if (c.ranges == 0) {
    std::printf("survey: no verdict possible: %s holds no anchor-to-anchor ranges (%s). Record them first: the anchors "
                "of a TREK1000 kit range each other (`ma` lines; record the anchor's USB output, or run serve and "
                "export-recording), see docs/commissioning.md. Nothing written.\n",
                path.c_str(), parser == "trek1000" ? "no valid `ma` lines" : "no `anchor_range` lines");
    return kExitNotDetermined;
  }

  const std::vector<std::string> ids = c.samples.ids();
  for (const auto& [id, z] : heights)
    if (!c.samples.has(id)) {
      std::string list;
      for (const auto& a : ids) list += (list.empty() ? "" : ", ") + a;
      throw UsageError("--height " + id + "=...: " + path + " has no anchor-to-anchor range of anchor " + id +
                       (ids.empty() ? std::string(" (it has none at all)") : " (its anchors: " + list + ")") +
                       "; check the id");
    }

  // Heights: --height, else the recording's anchor line, else estimated.
  std::map<std::string, double> z_given = heights;
  std::vector<std::string> z_from;
  for (const auto& id : ids) {
    if (heights.count(id)) {
      z_from.emplace_back("--height");
    } else if (const auto a = c.anchor_line_z.find(id); a != c.anchor_line_z.end()) {
      z_given[id] = a->second;
      z_from.emplace_back("anchor line");
    } else {
      z_from.emplace_back("estimated");
    }
  }
  for (const auto& [id, z] : c.anchor_line_z)
    if (!c.samples.has(id))
      std::printf("survey: the anchor line of %s is not used: %s has no anchor-to-anchor ranges\n", id.c_str(), id.c_str());
  if (c.samples.counters().over_cap > 0)
    std::printf("survey: %llu anchor-to-anchor ranges past the first %zu not used (the collector's cap; the earliest "
                "are kept)\n",
                static_cast<unsigned long long>(c.samples.counters().over_cap), c.samples.max_samples());
  const survey::SurveyInput input = c.samples.take_input(z_given);

  survey::SurveyOptions options;
  options.estimate_bias = !no_bias;
  const survey::SurveyResult r = survey::survey_anchors(input, options);

  if (!r.ok) {
    std::printf("survey: the ranges do not determine the layout: %s\n", r.verdict.c_str());
    for (const auto& w : r.warnings) std::printf("survey: warning: %s\n", w.c_str());
    if (!r.pairs.empty()) {
      std::printf("survey: the pairs measured (%zu anchors):\n", ids.size());
      print_pairs(ids, r.pairs, 30, false);
    }
    std::printf("survey: nothing written to %s (exit status %d)\n", out_path.c_str(), kExitNotDetermined);
    return kExitNotDetermined;
  }
  if (r.position.size() != ids.size() || r.sigma.size() != ids.size())
    throw std::runtime_error("the survey solver returned " + std::to_string(r.position.size()) + " positions for " +
                             std::to_string(ids.size()) + " anchors (a bug: please report it)");

  // ---- the summary ----
  int used = 0;
  for (const auto& p : r.pairs) used += p.used;
  std::printf("survey: %zu anchors, %zu pairs measured (%d used), %d iteration%s\n", ids.size(), r.pairs.size(), used,
              r.iterations, r.iterations == 1 ? "" : "s");
  std::printf("survey: frame: %s at x = y = 0, %s on the +x axis, %s at y > 0; z up, heights as given\n", ids[0].c_str(),
              ids[1].c_str(), ids[2].c_str());
  if (r.bias_estimated)
    std::printf("survey: common range bias %+.4f m (%+.1f cm) +- %.4f m (estimated; subtracted from every pair)\n",
                r.bias_m, r.bias_m * 100, r.bias_sigma_m);
  else
    std::printf("survey: common range bias not estimated (fixed at %+.4f m: %s)\n", r.bias_m,
                no_bias ? "--no-bias" : "too few pairs to tell it from the layout");
  std::printf("survey: rms residual %.4f m (%.1f cm) over the %d used pairs\n", r.rms_residual_m, r.rms_residual_m * 100,
              used);
  std::printf("  %-16s %10s %10s %10s   %-24s %s\n", "anchor", "x (m)", "y (m)", "z (m)", "1-sigma x, y, z (m)", "z from");
  for (std::size_t a = 0; a < ids.size(); ++a) {
    const fusion::Vec3 p = r.position[a] + fusion::Vec3::Zero();  // + 0: no -0 printed
    const auto& s = r.sigma[a];
    char sig[64];
    std::snprintf(sig, sizeof sig, "%.4f %.4f %.4f", s.x(), s.y(), s.z());
    std::printf("  %-16s %10.4f %10.4f %10.4f   %-24s %s\n", ids[a].c_str(), p.x(), p.y(), p.z(), sig,
                a < r.z_estimated.size() && r.z_estimated[a] ? "estimated" : z_from[a].c_str());
  }
  std::printf("survey: worst pairs (largest |residual| first):\n");
  print_pairs(ids, r.pairs, 5);
  for (const auto& w : r.warnings) std::printf("survey: warning: %s\n", w.c_str());

  // ---- SITE.json: the configuration-file format of `serve --config` ----
  json anchors = json::array();
  json z_source = json::object();
  for (std::size_t a = 0; a < ids.size(); ++a) {
    const auto& p = r.position[a];
    const auto& s = r.sigma[a];
    anchors.push_back({{"id", ids[a]},
                       {"x", round_to(p.x(), 4)},
                       {"y", round_to(p.y(), 4)},
                       {"z", round_to(p.z(), 4)},
                       {"sigma", {{"x", round_to(s.x(), 5)}, {"y", round_to(s.y(), 5)}, {"z", round_to(s.z(), 5)}}}});
    z_source[ids[a]] = a < r.z_estimated.size() && r.z_estimated[a] ? "estimated" : z_from[a];
  }
  json pairs = json::array();
  for (const auto& p : r.pairs)
    pairs.push_back({{"from", ids[p.i]},
                     {"to", ids[p.j]},
                     {"count", p.count},
                     {"median_m", round_to(p.median_m, 5)},
                     {"sigma_m", round_to(p.sigma_m, 5)},
                     {"fitted_m", round_to(p.fitted_m, 5)},
                     {"residual_m", round_to(p.residual_m, 5)},
                     {"weight", round_to(p.weight, 4)},
                     {"used", p.used}});
  const json doc = {
      {"version", 1},
      {"anchors", anchors},
      {"survey",
       {{"made_by", std::string("uwbfuse survey ") + kVersion},
        {"made_at", utc_now()},
        {"input", in_spec},
        {"input_lines", c.lines},
        {"anchor_ranges", c.ranges},
        {"skipped_lines", c.skipped},
        {"frame", ids[0] + " at x = y = 0, " + ids[1] + " on the +x axis, " + ids[2] + " at y > 0; z up"},
        {"z_from", z_source},
        {"bias_m", round_to(r.bias_m, 5)},
        {"bias_sigma_m", round_to(r.bias_sigma_m, 5)},
        {"bias_estimated", r.bias_estimated},
        {"rms_residual_m", round_to(r.rms_residual_m, 5)},
        {"iterations", r.iterations},
        {"pairs", pairs},
        {"warnings", r.warnings}}}};

  write_file_atomically(out_path, doc.dump(2) + '\n');
  std::printf("survey: wrote %s: load it with `uwbfuse serve --config %s --uwb PARSER@TRANSPORT` (or add \"sources\" "
              "to it)\n",
              out_path.c_str(), out_path.c_str());
  return 0;
}

}  // namespace uwbfuse::cli
