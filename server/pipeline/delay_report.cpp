#include "server/pipeline/delay_report.h"

#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

namespace uwbfuse::pipeline {

namespace {

using fusion::survey::delay_ticks;

double round_to(double v, double scale) { return std::round(v * scale) / scale + 0.0; }

std::string cm(double m) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.1f cm", m * 100);
  return buf;
}

std::string delay_words(const fusion::survey::DelayEstimate& d) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%+.1f cm (%+.1f ticks) +- %.1f cm", d.delta_m * 100, delay_ticks(d.delta_m), d.sigma_m * 100);
  return buf;
}

}  // namespace

nlohmann::json delay_json(const fusion::survey::DelayEstimate& d) {
  return {{"delta_m", round_to(d.delta_m, 1e6)},          {"delta_cm", round_to(d.delta_m * 100, 1e3)},
          {"ticks", round_to(delay_ticks(d.delta_m), 100)}, {"sigma_m", round_to(d.sigma_m, 1e6)},
          {"sigma_cm", round_to(d.sigma_m * 100, 1e3)},    {"sigma_ticks", round_to(delay_ticks(d.sigma_m), 100)}};
}

DelayVerdict tag_delay_verdict(const std::string& tag, const fusion::survey::TagDelayResult& r,
                               const std::vector<std::string>& anchor_ids) {
  if (!r.ok) return {false, "No result for " + tag + ": " + r.verdict + "."};
  std::string worst;
  double worst_m = 0.0;
  for (std::size_t k = 0; k < r.residual_bias_m.size() && k < anchor_ids.size(); ++k)
    if (std::abs(r.residual_bias_m[k]) > std::abs(worst_m)) {
      worst_m = r.residual_bias_m[k];
      worst = anchor_ids[k];
    }
  std::string words = tag + "'s antenna delay is " + delay_words(r.tag) + ".";
  bool good = true;
  if (r.tag.sigma_m > kDelaySigmaWarnM) {
    good = false;
    words += " Its uncertainty is large: the anchors disagree; check the point's coordinates and that the tag stood still, "
             "then measure again (longer, or on another point).";
  }
  if (std::abs(worst_m) > kResidualWarnM) {
    good = false;
    words += " " + worst + " reads " + cm(worst_m) + " beyond the delays: a blocked line of sight or a reflection from this "
             "point; the estimator's per-anchor bias absorbs it, but a second point tells a bad anchor from a bad spot.";
  } else if (!worst.empty()) {
    words += " Every anchor agrees within " + cm(std::abs(worst_m)).substr(1) + ".";
  }
  return {good, words};
}

DelayVerdict anchor_delays_verdict(const fusion::survey::AnchorDelayResult& r, const std::vector<std::string>& anchor_ids) {
  if (!r.ok) return {false, "The anchor delays are not determined: " + r.verdict + "."};
  bool good = true;
  std::string words;
  char buf[96];
  std::snprintf(buf, sizeof buf, "%zu anchor delays fitted, rms residual %.1f cm over the pairs.", r.anchor.size(),
                r.rms_residual_m * 100);
  words = buf;
  for (std::size_t k = 0; k < r.anchor.size() && k < anchor_ids.size(); ++k)
    if (r.anchor[k].sigma_m > kDelaySigmaWarnM) {
      good = false;
      words += " " + anchor_ids[k] + "'s delay is uncertain (+- " + cm(r.anchor[k].sigma_m).substr(1) +
               "): it ranges too few others; record longer or add pairs.";
    }
  for (const auto& w : r.warnings) {
    good = false;
    words += " " + w + ".";
  }
  return {good, words};
}

nlohmann::json tag_delay_json(const std::string& tag, const fusion::survey::TagDelayResult& r,
                              const std::vector<std::string>& anchor_ids) {
  const DelayVerdict v = tag_delay_verdict(tag, r, anchor_ids);
  nlohmann::json anchors = nlohmann::json::array();
  for (std::size_t k = 0; k < anchor_ids.size(); ++k) {
    const bool used = r.ok && k < r.count.size() && k < r.residual_bias_m.size() &&
                      r.count[k] >= fusion::survey::SurveyOptions{}.min_samples;
    anchors.push_back({{"id", anchor_ids[k]},
                       {"count", k < r.count.size() ? r.count[k] : 0},
                       {"residual_bias_m", used ? nlohmann::json(round_to(r.residual_bias_m[k], 1e6)) : nlohmann::json(nullptr)},
                       {"residual_bias_cm", used ? nlohmann::json(round_to(r.residual_bias_m[k] * 100, 1e3)) : nlohmann::json(nullptr)}});
  }
  return {{"ok", r.ok},
          {"tag", tag},
          {"delay", r.ok ? delay_json(r.tag) : nlohmann::json(nullptr)},
          {"anchors", anchors},
          {"good", v.good},
          {"verdict", v.words}};
}

}  // namespace uwbfuse::pipeline
