#include "fusion/survey/moved_anchor_monitor.h"

#include "fusion/survey/pair_statistics.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace uwbfuse::fusion::survey {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMaxRange = 1e4;        // m: anything longer is not an indoor range
constexpr double kDisorderS = 1.0;       // s: older than the newest range by more is out of order
// Another anchor explaining the residuals within this much chi-square (5 sigma of one pair) of
// the best cannot be ruled out.
constexpr double kAmbiguousChi2 = 25.0;
constexpr int kFitIterations = 6;

}  // namespace

const char* to_string(MonitorState s) {
  switch (s) {
    case MonitorState::NoData: return "no_data";
    case MonitorState::Ok: return "ok";
    case MonitorState::Drifting: return "drifting";
    case MonitorState::Alarm: return "alarm";
  }
  return "?";
}

MovedAnchorMonitor::MovedAnchorMonitor(std::vector<MonitoredAnchor> anchors, MovedAnchorConfig config,
                                       MovedAnchorPriors priors)
    : anchors_(std::move(anchors)), cfg_(config), priors_(std::move(priors)) {
  if (!(cfg_.sigma_m > 0) || !(cfg_.sigma_floor_m >= 0) || !(cfg_.threshold_sigmas > 0) || !(cfg_.hold_s >= 0) ||
      !(cfg_.clear_s >= 0) || !(cfg_.window_s > 0) || cfg_.max_samples_per_pair < 1 || cfg_.min_samples < 1 ||
      !(cfg_.eval_interval_s >= 0) || !(cfg_.displacement_prior_m > 0) || !(cfg_.vertical_sigma_max_m > 0))
    throw std::invalid_argument("MovedAnchorConfig: sigmas, window and prior must be > 0, times >= 0, counts >= 1");
  const int n = static_cast<int>(anchors_.size());
  const int pairs = n * (n - 1) / 2;
  status_.pairs.resize(static_cast<std::size_t>(pairs));
  pair_sigma_m_.assign(static_cast<std::size_t>(pairs), cfg_.sigma_m);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      PairStatus& s = status_.pairs[static_cast<std::size_t>(pair_index(i, j))];
      s.i = i;
      s.j = j;
      s.surveyed_m = (anchors_[i].p - anchors_[j].p).norm();
    }
  for (const PairSigma& ps : priors_.pair_sigmas) {
    const int a = anchor_index(ps.a), b = anchor_index(ps.b);
    if (a >= 0 && b >= 0 && a != b && ps.sigma_m > 0) pair_sigma_m_[static_cast<std::size_t>(pair_index(a, b))] = ps.sigma_m;
  }
  const std::size_t cap = static_cast<std::size_t>(cfg_.max_samples_per_pair);
  ring_t_.assign(cap * static_cast<std::size_t>(pairs), 0.0);
  ring_r_.assign(cap * static_cast<std::size_t>(pairs), 0.0);
  ring_head_.assign(static_cast<std::size_t>(pairs), 0);
  ring_count_.assign(static_cast<std::size_t>(pairs), 0);
  drifting_since_.assign(static_cast<std::size_t>(pairs), kNaN);
  watched_.assign(static_cast<std::size_t>(pairs), 0);
  medians_.assign(static_cast<std::size_t>(pairs), kNaN);
  sigmas_.assign(static_cast<std::size_t>(pairs), kNaN);
  scratch_.assign(std::max<std::size_t>(cap, static_cast<std::size_t>(pairs)), 0.0);
  status_.bias_estimated = !std::isfinite(priors_.common_bias_m);
}

int MovedAnchorMonitor::pair_index(int i, int j) const {
  if (i > j) std::swap(i, j);
  const int n = static_cast<int>(anchors_.size());
  return i * (2 * n - i - 1) / 2 + (j - i - 1);
}

int MovedAnchorMonitor::anchor_index(std::string_view id) const {
  for (std::size_t k = 0; k < anchors_.size(); ++k)
    if (anchors_[k].id == id) return static_cast<int>(k);
  return -1;
}

AnchorRangeResult MovedAnchorMonitor::add(double t, std::string_view from, std::string_view to, double d) {
  const int i = anchor_index(from), j = anchor_index(to);
  if (i < 0 || j < 0) {
    ++status_.counters.received;
    ++status_.counters.unknown_anchor;
    return AnchorRangeResult::UnknownAnchor;
  }
  return add(t, i, j, d);
}

AnchorRangeResult MovedAnchorMonitor::add(double t, int from, int to, double d) {
  MonitorCounters& c = status_.counters;
  ++c.received;
  const int n = static_cast<int>(anchors_.size());
  if (from < 0 || to < 0 || from >= n || to >= n) {
    ++c.unknown_anchor;
    return AnchorRangeResult::UnknownAnchor;
  }
  if (from == to) {
    ++c.same_anchor;
    return AnchorRangeResult::SameAnchor;
  }
  if (!std::isfinite(t) || !std::isfinite(d) || d <= 0.0 || d > kMaxRange) {
    ++c.bad_value;
    return AnchorRangeResult::BadValue;
  }
  if (t < newest_t_ - kDisorderS) {
    ++c.out_of_order;
    return AnchorRangeResult::OutOfOrder;
  }
  newest_t_ = std::max(newest_t_, t);
  const auto p = static_cast<std::size_t>(pair_index(from, to));
  const auto cap = static_cast<std::size_t>(cfg_.max_samples_per_pair);
  const std::size_t slot = p * cap + static_cast<std::size_t>(ring_head_[p]);
  ring_t_[slot] = t;
  ring_r_[slot] = d - status_.pairs[p].surveyed_m;
  ring_head_[p] = (ring_head_[p] + 1) % cfg_.max_samples_per_pair;
  ring_count_[p] = std::min(ring_count_[p] + 1, cfg_.max_samples_per_pair);
  ++c.used;
  if (t >= next_eval_t_) {
    evaluate(t);
    next_eval_t_ = t + cfg_.eval_interval_s;
  }
  return AnchorRangeResult::Used;
}

double MovedAnchorMonitor::bias_without(int k) {
  const std::vector<double>& medians = medians_;
  double* b = scratch_.data();
  int m = 0, all = 0;
  for (const PairStatus& s : status_.pairs) {
    const double v = medians[static_cast<std::size_t>(&s - status_.pairs.data())];
    if (!std::isfinite(v)) continue;
    ++all;
    if (s.i != k && s.j != k) b[m++] = v;
  }
  if (m > 0) return median_in_place(b, m);
  if (all == 0) return kNaN;
  for (const PairStatus& s : status_.pairs) {  // only pairs touching k: no better estimate than all of them
    const double v = medians[static_cast<std::size_t>(&s - status_.pairs.data())];
    if (std::isfinite(v)) b[m++] = v;
  }
  return median_in_place(b, m);
}

MovedAnchorMonitor::Hypothesis MovedAnchorMonitor::fit(int k) {
  const std::vector<double>& medians = medians_;
  const std::vector<double>& sigmas = sigmas_;
  Hypothesis h;
  h.anchor = k;
  h.bias = std::isfinite(priors_.common_bias_m) ? priors_.common_bias_m : bias_without(k);
  const int n = static_cast<int>(anchors_.size());
  const double lambda = 1.0 / (cfg_.displacement_prior_m * cfg_.displacement_prior_m);
  const Vec3& ak = anchors_[static_cast<std::size_t>(k)].p;
  // Gauss-Newton on the exact distances (a 0.3 m move on a 1.2 m baseline is 4 cm off the
  // linearisation), with the prior as a ridge on the displacement itself. Anchors at nearly one
  // height see a vertical move only in the second order: their pairs' noise would set the
  // vertical, so it is held at 0 unless the pairs determine it to vertical_sigma_max_m.
  bool vertical = true;
  for (int it = 0; it < kFitIterations; ++it) {
    Eigen::Matrix3d H = lambda * Eigen::Matrix3d::Identity();
    Vec3 g = -lambda * h.delta;
    for (int j = 0; j < n; ++j) {
      if (j == k) continue;
      const auto p = static_cast<std::size_t>(pair_index(k, j));
      if (!std::isfinite(medians[p])) continue;
      const Vec3 q = ak + h.delta - anchors_[static_cast<std::size_t>(j)].p;
      const double len = q.norm();
      if (len < 1e-6) continue;
      const Vec3 u = q / len;
      const double w = 1.0 / (sigmas[p] * sigmas[p]);
      const double res = (medians[p] - h.bias) - (len - status_.pairs[p].surveyed_m);
      H += w * u * u.transpose();
      g += w * res * u;
    }
    if (it == 0) {
      const Eigen::Matrix3d info = H - lambda * Eigen::Matrix3d::Identity();
      const Eigen::Matrix2d hh = info.topLeftCorner<2, 2>() + 1e-9 * Eigen::Matrix2d::Identity();
      const double z_info = info(2, 2) - info.block<1, 2>(2, 0) * hh.inverse() * info.block<2, 1>(0, 2);
      vertical = z_info * cfg_.vertical_sigma_max_m * cfg_.vertical_sigma_max_m >= 1.0;
    }
    if (!vertical) {
      H.row(2).setZero();
      H.col(2).setZero();
      H(2, 2) = 1.0;
      g(2) = 0.0;
    }
    const Vec3 step = H.ldlt().solve(g);
    if (!step.allFinite()) break;
    h.delta += step;
    if (step.norm() < 1e-6) break;
  }
  h.chi2 = 0.0;
  for (std::size_t p = 0; p < status_.pairs.size(); ++p) {
    if (!std::isfinite(medians[p])) continue;
    const PairStatus& s = status_.pairs[p];
    double e = medians[p] - h.bias;
    if (s.i == k || s.j == k) {
      const int j = s.i == k ? s.j : s.i;
      e -= (ak + h.delta - anchors_[static_cast<std::size_t>(j)].p).norm() - s.surveyed_m;
    }
    h.chi2 += (e / sigmas[p]) * (e / sigmas[p]);
  }
  return h;
}

void MovedAnchorMonitor::evaluate(double t) {
  status_.t = t;
  ++status_.evaluations;
  const std::size_t pairs = status_.pairs.size();
  const auto cap = static_cast<std::size_t>(cfg_.max_samples_per_pair);
  const double from_t = t - cfg_.window_s;
  int judged = 0;
  for (std::size_t p = 0; p < pairs; ++p) {
    int m = 0;
    for (int e = 0; e < ring_count_[p]; ++e) {
      const std::size_t slot = p * cap + static_cast<std::size_t>(e);
      if (ring_t_[slot] >= from_t) scratch_[static_cast<std::size_t>(m++)] = ring_r_[slot];
    }
    status_.pairs[p].samples = m;
    if (m >= cfg_.min_samples) {
      medians_[p] = median_in_place(scratch_.data(), m);
      sigmas_[p] = std::max(kMedianEfficiency * pair_sigma_m_[p] / std::sqrt(static_cast<double>(m)), cfg_.sigma_floor_m);
      ++judged;
    } else {
      medians_[p] = kNaN;
      sigmas_[p] = kNaN;
    }
  }
  status_.judged_pairs = judged;

  double bias = kNaN;
  if (std::isfinite(priors_.common_bias_m)) {
    bias = priors_.common_bias_m;
  } else if (judged > 0) {
    int m = 0;
    for (std::size_t p = 0; p < pairs; ++p)
      if (std::isfinite(medians_[p])) scratch_[static_cast<std::size_t>(m++)] = medians_[p];
    bias = median_in_place(scratch_.data(), m);
  }

  // The no-move hypothesis first; the per-anchor fits only when it leaves a pair beyond the
  // threshold (or an alarm is up and needs its anchor and displacement kept current).
  double chi2_none = 0.0;
  bool beyond = false;
  for (std::size_t p = 0; p < pairs; ++p) {
    if (!std::isfinite(medians_[p])) continue;
    const double z = (medians_[p] - bias) / sigmas_[p];
    chi2_none += z * z;
    beyond = beyond || std::abs(z) > cfg_.threshold_sigmas;
  }
  Hypothesis best, second;
  best.chi2 = second.chi2 = kInf;
  int anchors_ranged = 0;
  if (judged > 0 && (beyond || status_.alarm.active)) {
    for (int k = 0; k < static_cast<int>(anchors_.size()); ++k) {
      int touching = 0;
      for (int j = 0; j < static_cast<int>(anchors_.size()); ++j)
        touching += j != k && std::isfinite(medians_[static_cast<std::size_t>(pair_index(k, j))]);
      if (touching == 0) continue;
      ++anchors_ranged;
      const Hypothesis h = fit(k);
      if (h.chi2 < best.chi2) {
        second = best;
        best = h;
      } else if (h.chi2 < second.chi2) {
        second = h;
      }
    }
  }
  const bool use_fit = best.anchor >= 0 && best.chi2 < chi2_none;
  if (use_fit) bias = best.bias;
  status_.common_bias_m = bias;

  bool any_drifting = false;
  bool hold_reached = false;
  for (std::size_t p = 0; p < pairs; ++p) {
    PairStatus& s = status_.pairs[p];
    if (!std::isfinite(medians_[p])) {
      s.residual_m = s.sigma_m = kNaN;
      s.drifting = false;
      s.drifting_for_s = 0.0;
      drifting_since_[p] = kNaN;
      continue;
    }
    s.residual_m = medians_[p] - bias;
    s.sigma_m = sigmas_[p];
    s.drifting = std::abs(s.residual_m) > cfg_.threshold_sigmas * s.sigma_m;
    if (s.drifting && std::isnan(drifting_since_[p])) drifting_since_[p] = t;
    if (!s.drifting) drifting_since_[p] = kNaN;
    s.drifting_for_s = s.drifting ? t - drifting_since_[p] : 0.0;
    any_drifting = any_drifting || s.drifting;
    hold_reached = hold_reached || (s.drifting && s.drifting_for_s >= cfg_.hold_s);
  }

  MovedAnchorAlarm& a = status_.alarm;
  if (!a.active && hold_reached) {
    a = MovedAnchorAlarm{};
    a.active = true;
    a.raised_t = t;
    ++status_.counters.alarms_raised;
  }
  if (a.active) {
    if (use_fit) {
      a.anchor = best.anchor;
      a.displacement_m = best.delta;
      a.explained = chi2_none > 0 ? std::clamp(1.0 - best.chi2 / chi2_none, 0.0, 1.0) : 0.0;
      a.ambiguous = anchors_ranged < 4 || second.chi2 - best.chi2 < kAmbiguousChi2;
    }
    // Cleared only by evidence: every pair that was drifting is judged again and within the
    // threshold, for clear_s. A pair that fell silent keeps the alarm up.
    if (any_drifting) {
      for (std::size_t p = 0; p < pairs; ++p) watched_[p] = status_.pairs[p].drifting;
      clean_since_ = kNaN;
    } else {
      bool watched_judged = true;
      for (std::size_t p = 0; p < pairs; ++p) watched_judged = watched_judged && (!watched_[p] || std::isfinite(medians_[p]));
      if (!watched_judged) clean_since_ = kNaN;
      else if (std::isnan(clean_since_)) clean_since_ = t;
      if (watched_judged && t - clean_since_ >= cfg_.clear_s) {
        a = MovedAnchorAlarm{};
        std::fill(watched_.begin(), watched_.end(), 0);
        clean_since_ = kNaN;
      }
    }
  }
  a.pairs.clear();
  if (a.active && a.anchor >= 0) {
    for (std::size_t p = 0; p < pairs; ++p) {
      const PairStatus& s = status_.pairs[p];
      if ((s.i == a.anchor || s.j == a.anchor) && std::isfinite(s.residual_m)) a.pairs.push_back(static_cast<int>(p));
    }
    std::sort(a.pairs.begin(), a.pairs.end(), [this](int x, int y) {
      return std::abs(status_.pairs[static_cast<std::size_t>(x)].residual_m) >
             std::abs(status_.pairs[static_cast<std::size_t>(y)].residual_m);
    });
  }

  status_.state = a.active ? MonitorState::Alarm
                  : any_drifting ? MonitorState::Drifting
                  : judged > 0   ? MonitorState::Ok
                                 : MonitorState::NoData;
}

}  // namespace uwbfuse::fusion::survey
