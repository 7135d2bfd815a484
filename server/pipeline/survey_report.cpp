#include "server/pipeline/survey_report.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "fusion/survey/frame_fit.h"

namespace uwbfuse::pipeline {
namespace {

using nlohmann::json;
namespace survey = fusion::survey;

// Millimetres are the survey's resolution; more digits are noise in the answer.
double mm(double v) { return std::round(v * 1e4) / 1e4 + 0.0; }
json xyz(const fusion::Vec3& p) { return {{"x", mm(p.x())}, {"y", mm(p.y())}, {"z", mm(p.z())}}; }

}  // namespace

SurveyReport make_survey_report(const std::vector<std::string>& ids, const survey::SurveyResult& r,
                                const std::vector<std::string>& z_from,
                                const std::vector<drivers::AnchorPosition>& configured) {
  SurveyReport out;
  json& res = out.result;
  res["ok"] = r.ok;
  res["verdict"] = r.ok ? json(nullptr) : json(r.verdict);
  res["warnings"] = r.warnings;
  json pairs = json::array();
  for (const auto& p : r.pairs)
    pairs.push_back({{"from", ids[p.i]}, {"to", ids[p.j]}, {"count", p.count}, {"median_m", mm(p.median_m)},
                     {"sigma_m", mm(p.sigma_m)}, {"fitted_m", r.ok ? json(mm(p.fitted_m)) : json(nullptr)},
                     {"residual_m", r.ok ? json(mm(p.residual_m)) : json(nullptr)},
                     {"weight", r.ok ? json(std::round(p.weight * 100) / 100) : json(nullptr)}, {"used", p.used}});
  res["pairs"] = pairs;
  if (!r.ok || r.position.size() != ids.size() || r.sigma.size() != ids.size()) {
    res["ok"] = false;
    if (r.ok) res["verdict"] = "the solver returned a layout of the wrong size (a bug: please report it)";
    return out;
  }

  std::map<std::string, const drivers::AnchorPosition*> conf;
  for (const auto& a : configured) conf[a.id] = &a;
  std::vector<fusion::Vec3> from, to;
  for (std::size_t k = 0; k < ids.size(); ++k)
    if (const auto c = conf.find(ids[k]); c != conf.end()) {
      from.push_back(r.position[k]);
      to.push_back(c->second->p);
    }
  const survey::FrameFit fit = survey::fit_rigid_2d(from, to);
  if (fit.ok) {
    res["frame"] = "configured";
    res["frame_fit"] = {{"anchors", fit.points}, {"rms_m", mm(fit.rms_m)},
                        {"rotation_deg", std::round(fit.rotation_rad * 180 / M_PI * 100) / 100},
                        {"reflected", fit.reflected},
                        {"translation_m", {{"x", mm(fit.translation.x())}, {"y", mm(fit.translation.y())}}}};
  } else {
    res["frame"] = "survey";
    res["frame_fit"] = nullptr;
    res["frame_note"] = ids[0] + " at x = y = 0, " + ids[1] + " on the +x axis, " + ids[2] +
                        " at y > 0; fewer than two surveyed anchors are configured, so the site's frame is unknown";
  }
  res["bias_m"] = mm(r.bias_m);
  res["bias_sigma_m"] = mm(r.bias_sigma_m);
  res["bias_estimated"] = r.bias_estimated;
  res["rms_residual_m"] = mm(r.rms_residual_m);
  res["iterations"] = r.iterations;

  json anchors = json::array();
  std::vector<drivers::AnchorPosition> surveyed;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const fusion::Vec3 p = fit.ok ? fit.apply(r.position[k]) : r.position[k];
    fusion::Vec3 s = r.sigma[k];
    if (fit.ok) {
      // The survey frame's sigmas are relative to the anchors that fix it (theirs are 0); in the
      // configured frame the fit's own uncertainty adds to every anchor: its centroid's standard
      // error from the fit residual, rms / sqrt(n), per horizontal axis.
      s = fit.apply_sigma(s);
      const double frame = fit.rms_m / std::sqrt(static_cast<double>(fit.points));
      s.x() = std::hypot(s.x(), frame);
      s.y() = std::hypot(s.y(), frame);
    }
    json a = {{"id", ids[k]}, {"x", mm(p.x())}, {"y", mm(p.y())}, {"z", mm(p.z())}, {"sigma_m", xyz(s)},
              {"z_from", k < r.z_estimated.size() && r.z_estimated[k] ? "estimated" : z_from[k]}};
    if (const auto c = conf.find(ids[k]); c != conf.end()) {
      const fusion::Vec3 d = p - c->second->p;
      a["configured"] = xyz(c->second->p);
      a["difference_m"] = {{"x", mm(d.x())}, {"y", mm(d.y())}, {"z", mm(d.z())}, {"horizontal", mm(d.head<2>().norm())},
                           {"total", mm(d.norm())}};
    } else {
      a["configured"] = nullptr;
      a["difference_m"] = nullptr;
    }
    anchors.push_back(std::move(a));
    surveyed.push_back({ids[k], p});
  }
  res["anchors"] = anchors;
  // The applied layout keeps the configured order; anchors new to the site go last. Configured
  // anchors the survey did not hear keep their place where the frames agree (and must be
  // dropped where they do not: their coordinates mean nothing in the survey's frame).
  json missing = json::array();
  for (const auto& c : configured) {
    const auto a = std::find_if(surveyed.begin(), surveyed.end(), [&](const auto& x) { return x.id == c.id; });
    if (a != surveyed.end()) {
      out.layout.push_back(*a);
    } else {
      if (fit.ok) out.layout.push_back(c);
      missing.push_back(c.id);
    }
  }
  for (const auto& a : surveyed)
    if (!conf.count(a.id)) out.layout.push_back(a);
  res["not_surveyed"] = missing;
  res["apply_keeps_not_surveyed"] = fit.ok;
  return out;
}

}  // namespace uwbfuse::pipeline
