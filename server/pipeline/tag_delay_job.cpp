#include "server/pipeline/tag_delay_job.h"

#include <algorithm>
#include <cmath>

#include "server/pipeline/delay_report.h"
#include "server/pipeline/measurement_fields.h"

namespace uwbfuse::pipeline {

namespace {
// Without one range epoch of the tag for this long past the duration, the job gives up.
constexpr double kNoRangesGrace = 10.0;  // s
}  // namespace

const char* to_string(TagDelayState s) {
  switch (s) {
    case TagDelayState::Idle: return "idle";
    case TagDelayState::Waiting: return "waiting";
    case TagDelayState::Collecting: return "collecting";
    case TagDelayState::Done: return "done";
    case TagDelayState::Failed: return "failed";
  }
  return "?";
}

bool TagDelayJob::start(const TagDelayRequest& request, std::string& why) {
  std::lock_guard lock(mu_);
  if (state_ == TagDelayState::Waiting || state_ == TagDelayState::Collecting) {
    why = "a tag-delay calibration of " + request_.tag + " is already running; wait for it (GET shows its progress)";
    return false;
  }
  request_ = request;
  state_ = TagDelayState::Waiting;
  have_requested_at_ = false;
  epochs_ = ranges_total_ = dropped_full_ = unknown_anchor_ = 0;
  ranges_.clear();
  anchor_ids_.clear();
  failure_.clear();
  result_json_ = nullptr;
  result_.reset();
  active_.store(true, std::memory_order_release);
  return true;
}

void TagDelayJob::cancel() {
  std::lock_guard lock(mu_);
  if (state_ == TagDelayState::Waiting || state_ == TagDelayState::Collecting) state_ = TagDelayState::Idle;
  active_.store(false, std::memory_order_release);
}

void TagDelayJob::begin(double t, const std::vector<drivers::AnchorPosition>& anchors, const AntennaDelays& delays) {
  state_ = TagDelayState::Collecting;
  t0_ = t_last_ = t;
  anchor_ids_.clear();
  anchor_positions_.clear();
  anchor_delays_.clear();
  for (const auto& a : anchors) {
    anchor_ids_.push_back(a.id);
    anchor_positions_.push_back(a.p);
    const auto it = delays.anchors.find(a.id);
    anchor_delays_.push_back(it == delays.anchors.end() ? 0.0 : it->second.delta_m);
  }
  ranges_.assign(anchors.size(), {});
  for (auto& r : ranges_) r.reserve(256);
}

void TagDelayJob::observe(const drivers::Measurement& m, const std::vector<drivers::AnchorPosition>& anchors,
                          const AntennaDelays& delays) {
  std::lock_guard lock(mu_);
  const double t = time_of(m, NAN);
  if (!std::isfinite(t)) return;
  if (!have_requested_at_) {
    requested_at_ = t;
    have_requested_at_ = true;
  }
  const auto* r = std::get_if<drivers::RangeReport>(&m);
  const bool ours = r && !r->raw && r->tag == request_.tag && r->n > 0;
  if (state_ == TagDelayState::Waiting) {
    if (ours && !anchors.empty()) {
      begin(t, anchors, delays);
    } else {
      if (t - requested_at_ > request_.duration_s + kNoRangesGrace) {
        state_ = TagDelayState::Failed;
        failure_ = "no ranges of " + request_.tag + " arrived in " + std::to_string(static_cast<int>(request_.duration_s + kNoRangesGrace)) +
                   " s: check that the tag is powered and in reach of the anchors (GET /api/v1/health)";
        active_.store(false, std::memory_order_release);
      }
      return;
    }
  }
  if (state_ != TagDelayState::Collecting) return;
  if (ours) {
    ++epochs_;
    t_last_ = t;
    for (int i = 0; i < r->n; ++i) {
      int k = -1;
      for (std::size_t a = 0; a < anchor_ids_.size(); ++a)
        if (anchor_ids_[a] == r->ranges[i].anchor) k = static_cast<int>(a);
      if (k < 0) {
        ++unknown_anchor_;
        continue;
      }
      auto& v = ranges_[static_cast<std::size_t>(k)];
      if (v.size() >= kMaxRangesPerAnchor) {
        ++dropped_full_;
        continue;
      }
      v.push_back(r->ranges[i].d);
      ++ranges_total_;
    }
  }
  if (t - t0_ >= request_.duration_s) finish();
}

void TagDelayJob::finish() {
  active_.store(false, std::memory_order_release);
  const fusion::survey::TagDelayResult r =
      fusion::survey::calibrate_tag_delay(request_.point, anchor_positions_, anchor_delays_, ranges_);
  result_json_ = tag_delay_json(request_.tag, r, anchor_ids_);
  if (r.ok) {
    state_ = TagDelayState::Done;
    result_ = Result{request_.tag, r.tag, request_.point_name};
  } else {
    state_ = TagDelayState::Failed;
    failure_ = r.verdict;
  }
}

nlohmann::json TagDelayJob::status() const {
  std::lock_guard lock(mu_);
  nlohmann::json out = {{"state", to_string(state_)}};
  if (state_ == TagDelayState::Idle && request_.tag.empty()) return out;
  const double elapsed = state_ == TagDelayState::Collecting || state_ == TagDelayState::Done ? t_last_ - t0_ : 0.0;
  nlohmann::json per_anchor = nlohmann::json::object();
  for (std::size_t k = 0; k < anchor_ids_.size() && k < ranges_.size(); ++k) per_anchor[anchor_ids_[k]] = ranges_[k].size();
  out.update({{"tag", request_.tag},
              {"point", {{"name", request_.point_name}, {"x", request_.point.x()}, {"y", request_.point.y()}, {"z", request_.point.z()}}},
              {"duration_s", request_.duration_s},
              {"elapsed_s", std::round(std::min(elapsed, request_.duration_s) * 10) / 10},
              {"epochs", epochs_},
              {"ranges", ranges_total_},
              {"ranges_per_anchor", per_anchor},
              {"dropped_full", dropped_full_},
              {"unknown_anchor", unknown_anchor_},
              {"max_ranges_per_anchor", kMaxRangesPerAnchor},
              {"result", result_json_},
              {"error", failure_.empty() ? nlohmann::json(nullptr) : nlohmann::json(failure_)}});
  return out;
}

std::optional<TagDelayJob::Result> TagDelayJob::result() const {
  std::lock_guard lock(mu_);
  return result_;
}

}  // namespace uwbfuse::pipeline
