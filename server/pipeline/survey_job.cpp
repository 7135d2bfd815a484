#include "server/pipeline/survey_job.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "fusion/survey/anchor_survey.h"
#include "server/os/thread_role.h"
#include "server/os/wall_clock.h"
#include "server/pipeline/survey_report.h"

namespace uwbfuse::pipeline {
namespace {

using nlohmann::json;
namespace survey = fusion::survey;

double seconds(std::chrono::steady_clock::duration d) { return std::chrono::duration<double>(d).count(); }

bool same_layout(const std::vector<drivers::AnchorPosition>& a, const std::vector<drivers::AnchorPosition>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k)
    if (a[k].id != b[k].id || a[k].p != b[k].p) return false;
  return true;
}

std::string format_s(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", std::round(s * 10) / 10);
  return buf;
}

}  // namespace

const char* SurveyJob::to_string(State s) {
  switch (s) {
    case State::Idle: return "idle";
    case State::Collecting: return "collecting";
    case State::Solving: return "solving";
    case State::Done: return "done";
    case State::Failed: return "failed";
    case State::Cancelled: return "cancelled";
  }
  return "idle";
}

SurveyJob::~SurveyJob() {
  {
    std::lock_guard lock(mu_);
    cancel_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void SurveyJob::on_anchor_range(const drivers::InterAnchorRange& r) {
  bool full = false;
  {
    std::lock_guard lock(mu_);
    if (state_ != State::Collecting || clock_full_) return;
    if (!std::isfinite(r.t)) {
      ++no_time_;
      ++counters_.ranges_rejected;
      return;
    }
    if (!heard_) {
      heard_ = true;
      t_first_ = t_last_ = r.t;
    }
    if (r.t - t_first_ > request_.duration_s) {
      ++late_;
      clock_full_ = true;
      full = true;
    } else {
      t_last_ = std::max(t_last_, r.t);
      switch (collector_.add(r.from, r.to, r.d)) {
        case survey::CollectResult::Added: ++counters_.ranges_collected; break;
        case survey::CollectResult::OverCap: ++counters_.ranges_over_cap; break;
        default: ++counters_.ranges_rejected; break;
      }
    }
  }
  if (full) {
    collecting_.store(false, std::memory_order_release);
    wake_.notify_all();
  }
}

bool SurveyJob::start(server::api::SurveyRequest request) {
  std::lock_guard one(start_mu_);
  std::unique_lock lock(mu_);
  if (state_ == State::Collecting || state_ == State::Solving) return false;
  if (thread_.joinable()) {  // the last job's thread has finished (its state says so): reap it
    lock.unlock();
    thread_.join();
    lock.lock();
  }
  request_ = std::move(request);
  collector_ = survey::SurveyCollector(opt_.max_samples);
  started_ = Clock::now();
  finished_ = {};
  started_ts_ = server::os::wall_clock_ms();
  t_first_ = t_last_ = 0;
  heard_ = clock_full_ = cancel_ = applied_ = false;
  late_ = no_time_ = 0;
  message_.clear();
  pairs_ = json::array();
  anchors_seen_.clear();
  result_ = nullptr;
  layout_.clear();
  state_ = State::Collecting;
  collecting_.store(true, std::memory_order_release);
  thread_ = std::thread(&SurveyJob::run, this);
  return true;
}

bool SurveyJob::cancel() {
  {
    std::lock_guard lock(mu_);
    if (state_ != State::Collecting && state_ != State::Solving) return false;
    cancel_ = true;
  }
  wake_.notify_all();
  return true;
}

void SurveyJob::finish(State state, std::string message) {
  state_ = state;
  message_ = std::move(message);
  finished_ = Clock::now();
  collecting_.store(false, std::memory_order_release);
  if (state == State::Done) ++counters_.done;
  if (state == State::Failed) ++counters_.failed;
  if (state == State::Cancelled) ++counters_.cancelled;
}

void SurveyJob::run() {
  server::os::set_thread_role("uwbfuse-survey", server::os::ThreadRole::Normal);
  std::unique_lock lock(mu_);
  const double quiet_limit = std::min(opt_.no_ranges_timeout_s, request_.duration_s);
  bool by_wall = false;
  for (;;) {
    if (cancel_) return finish(State::Cancelled, "cancelled before the solve");
    if (clock_full_) break;
    const double wall = seconds(Clock::now() - started_);
    if (!heard_ && wall >= quiet_limit)
      return finish(State::Failed,
                    "no anchor-to-anchor ranges received in " + format_s(quiet_limit) +
                        " s: the sources give none (TREK1000 `ma` lines from an anchor's USB port, or a recording's "
                        "anchor_range lines; the simulator of `serve --sim paper` sends none); docs/commissioning.md");
    if (wall >= request_.duration_s + opt_.wall_grace_s) {
      by_wall = true;
      break;
    }
    wake_.wait_for(lock, std::chrono::milliseconds(100));
  }
  collecting_.store(false, std::memory_order_release);
  state_ = State::Solving;
  for (const auto& p : collector_.pair_counts())
    pairs_.push_back({{"from", collector_.ids()[p.i]}, {"to", collector_.ids()[p.j]}, {"count", p.count}});
  anchors_seen_ = collector_.ids();
  if (collector_.counters().added == 0) {
    return finish(State::Failed, "every anchor-to-anchor range received was refused (" +
                                     std::to_string(collector_.counters().same_anchor) + " from an anchor to itself, " +
                                     std::to_string(collector_.counters().bad_distance) +
                                     " with a distance out of range); check the sources' output");
  }

  // Heights: the request's, else the configured z (as `uwbfuse survey` uses a recording's anchor lines).
  std::map<std::string, double> heights;
  std::vector<std::string> z_from;
  for (const auto& id : anchors_seen_) {
    if (const auto h = request_.heights.find(id); h != request_.heights.end()) {
      heights[id] = h->second;
      z_from.emplace_back("request");
      continue;
    }
    const auto c = std::find_if(request_.configured.begin(), request_.configured.end(),
                                [&](const drivers::AnchorPosition& a) { return a.id == id; });
    if (c != request_.configured.end()) {
      heights[id] = c->p.z();
      z_from.emplace_back("configured");
    } else {
      z_from.emplace_back("estimated");
    }
  }
  survey::SurveyInput input = collector_.take_input(heights);
  survey::SurveyOptions options;
  options.estimate_bias = request_.bias;
  const std::vector<drivers::AnchorPosition> configured = request_.configured;
  std::vector<std::string> notes;
  for (const auto& [id, z] : request_.heights)
    if (!heights.count(id)) notes.push_back("the height given for " + id + " is not used: " + id + " sent no anchor-to-anchor ranges");
  if (by_wall)
    notes.push_back("the measurement clock covered " + format_s(t_last_ - t_first_) + " s of the " +
                    format_s(request_.duration_s) + " s asked for; the wall clock ended the collection (a source "
                    "stalled or ended?)");
  if (collector_.counters().over_cap > 0)
    notes.push_back(std::to_string(collector_.counters().over_cap) + " ranges past the first " +
                    std::to_string(opt_.max_samples) + " were not used (the survey's sample cap)");

  lock.unlock();  // the solve: requests read the "solving" state meanwhile
  const survey::SurveyResult r = survey::survey_anchors(input, options);
  SurveyReport report = make_survey_report(anchors_seen_, r, z_from, configured);
  for (auto& n : notes) report.result["warnings"].push_back(std::move(n));
  lock.lock();

  result_ = std::move(report.result);
  layout_ = std::move(report.layout);
  if (cancel_) return finish(State::Cancelled, "cancelled during the solve");
  if (!result_.value("ok", false))
    return finish(State::Failed, "the ranges do not determine the layout: " + result_.value("verdict", std::string()));
  finish(State::Done, "");
}

double SurveyJob::progress_locked() const {
  if (state_ == State::Done || state_ == State::Solving) return 1.0;
  if (!heard_ || request_.duration_s <= 0) return 0.0;
  return std::clamp((t_last_ - t_first_) / request_.duration_s, 0.0, 1.0);
}

json SurveyJob::status() const {
  std::lock_guard lock(mu_);
  json s = {{"state", to_string(state_)}, {"progress", std::round(progress_locked() * 1000) / 1000}};
  if (state_ == State::Idle) {
    s["message"] = "no survey has run since the server started; POST /api/v1/survey starts one (admin)";
    return s;
  }
  const auto end = finished_ == Clock::time_point{} ? Clock::now() : finished_;
  s["started_ts"] = started_ts_;
  s["elapsed_s"] = std::round(seconds(end - started_) * 10) / 10;
  s["measured_s"] = heard_ ? std::round((t_last_ - t_first_) * 10) / 10 : 0.0;
  s["duration_s"] = request_.duration_s;
  s["bias"] = request_.bias;
  s["heights"] = request_.heights;
  const auto& c = collector_.counters();
  s["ranges"] = c.added;
  s["dropped"] = {{"over_cap", c.over_cap}, {"rejected", c.same_anchor + c.bad_distance + no_time_}, {"late", late_}};
  if (state_ == State::Collecting) {
    json pairs = json::array();
    for (const auto& p : collector_.pair_counts())
      pairs.push_back({{"from", collector_.ids()[p.i]}, {"to", collector_.ids()[p.j]}, {"count", p.count}});
    s["pairs"] = pairs;
    s["anchors_seen"] = collector_.ids();
  } else {
    s["pairs"] = pairs_;
    s["anchors_seen"] = anchors_seen_;
  }
  s["message"] = message_.empty() ? json(nullptr) : json(message_);
  s["result"] = result_;
  s["applied"] = applied_;
  return s;
}

json SurveyJob::health() const {
  std::lock_guard lock(mu_);
  return {{"state", to_string(state_)}, {"progress", std::round(progress_locked() * 1000) / 1000}};
}

SurveyJobCounters SurveyJob::counters() const {
  std::lock_guard lock(mu_);
  return counters_;
}

server::api::SurveyApply SurveyJob::take_apply(const std::vector<drivers::AnchorPosition>& current) {
  std::lock_guard lock(mu_);
  if (state_ != State::Done)
    return {{}, std::string("no successful survey to apply (state: ") + to_string(state_) +
                    "); POST /api/v1/survey and wait for state done"};
  if (applied_) return {{}, "this survey was already applied; run a new one (POST /api/v1/survey)"};
  if (!same_layout(current, request_.configured))
    return {{}, "the configured anchors changed since this survey began (a PUT, restore or another apply): its "
                "comparison and frame are stale; run a new survey"};
  applied_ = true;
  return {layout_, ""};
}

}  // namespace uwbfuse::pipeline
