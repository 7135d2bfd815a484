#include "fusion/sim/range_model.h"

#include <algorithm>
#include <cmath>

#include "fusion/sim/rounding.h"

namespace uwbfuse::fusion::sim {
namespace {

double uniform(Rng& r, double lo, double hi) { return lo + (hi - lo) * r.uniform(); }

}  // namespace

void make_ideal(RangeModelConfig& c) {
  c.sigma_m = c.sigma_per_m = 0.0;
  c.outlier_probability = 0.0;
  c.burst_rate_hz = 0.0;
  c.dropout_probability = 0.0;
  c.max_range_m = c.dropout_ramp_start_m = 1e9;
  c.resolution_m = 0.0;
}

RangeModel::RangeModel(const RangeModelConfig& config, std::vector<Vec3> anchors, AntennaAt antenna, double t_end,
                       double time_resolution, std::uint64_t seed)
    : cfg_(config), anchors_(std::move(anchors)), antenna_(std::move(antenna)), t_end_(t_end),
      res_(time_resolution), rng_(seed) {
  for (std::size_t k = 0; k < anchors_.size(); ++k)
    bias_.push_back(cfg_.common_offset_m + uniform(rng_, cfg_.anchor_bias_min_m, cfg_.anchor_bias_max_m));
  // Bursts: a Poisson process of starts over the run, from their own stream so that the rate
  // does not move the per-range draws.
  if (cfg_.burst_rate_hz > 0.0 && !anchors_.empty()) {
    Rng rb(splitmix64(seed ^ 0x6275727374000000ull));
    double t = rb.exponential(1.0 / cfg_.burst_rate_hz);
    while (t < t_end_) {
      NlosBurst b;
      b.t0 = t;
      b.t1 = t + uniform(rb, cfg_.burst_min_s, cfg_.burst_max_s);
      b.anchor = std::min(static_cast<int>(rb.uniform() * anchors_.size()), static_cast<int>(anchors_.size()) - 1);
      b.excess = uniform(rb, cfg_.burst_excess_min_m, cfg_.burst_excess_max_m);
      bursts_.push_back(b);
      t += rb.exponential(1.0 / cfg_.burst_rate_hz);
    }
  }
  advance();
}

double RangeModel::slot_time(std::uint64_t j) const {
  const auto N = static_cast<std::uint64_t>(anchors_.size());
  const double t = cfg_.first_slot_s + static_cast<double>(j / N) / cfg_.rate_hz +
                   static_cast<double>(j % N) / (static_cast<double>(N) * cfg_.rate_hz);
  return round_to_step(t, res_);
}

const NlosBurst* RangeModel::burst_at(int anchor, double t) const {
  // Bursts are in order of their starts and last at most burst_max_s: only those starting in
  // (t - burst_max_s, t] can cover t.
  auto it = std::lower_bound(bursts_.begin(), bursts_.end(), t - cfg_.burst_max_s,
                             [](const NlosBurst& b, double t0) { return b.t0 < t0; });
  for (; it != bursts_.end() && it->t0 <= t; ++it)
    if (it->anchor == anchor && t < it->t1) return &*it;
  return nullptr;
}

void RangeModel::take(SiteEvent& ev) {
  ev.kind = SiteEvent::Kind::Range;
  ev.t = ready_->t;
  ev.range = ready_->range;
  ev.range_truth = ready_->truth;
  advance();
}

void RangeModel::advance() {
  ready_.reset();
  if (anchors_.empty()) return;
  while (true) {
    const double t = slot_time(slot_);
    const int k = static_cast<int>(slot_ % anchors_.size());
    ++slot_;
    if (t > t_end_) return;
    // Every draw for every slot, used or not: a dropout or a LOS range does not shift the
    // stream, so changing one rate leaves the other ranges' numbers alone.
    const double u_drop = rng_.uniform();
    const double n = rng_.normal();
    const double u_out = rng_.uniform();
    const double e_out = rng_.exponential(cfg_.outlier_mean_m);
    const double n_jit = rng_.normal();
    const double n_shadow = rng_.normal();
    const double n_gap = rng_.normal();
    const double u_gap = rng_.uniform();
    const double u_loss = rng_.uniform();

    const double dist = (antenna_(t) - anchors_[k]).norm();
    double p_drop = cfg_.dropout_probability;
    if (dist >= cfg_.max_range_m)
      p_drop = 1.0;
    else if (dist > cfg_.dropout_ramp_start_m)
      p_drop += (1.0 - p_drop) * (dist - cfg_.dropout_ramp_start_m) / (cfg_.max_range_m - cfg_.dropout_ramp_start_m);
    if (u_drop < p_drop) continue;

    RangeTruth truth;
    truth.distance = dist;
    truth.bias = bias_[k];
    if (const NlosBurst* b = burst_at(k, t)) {
      truth.link = RangeTruth::Link::Burst;
      truth.excess = std::max(0.02, b->excess + cfg_.burst_jitter_m * n_jit);
    } else if (u_out < cfg_.outlier_probability) {
      truth.link = RangeTruth::Link::Outlier;
      truth.excess = cfg_.outlier_min_m + e_out;
    }
    truth.noise = (cfg_.sigma_m + cfg_.sigma_per_m * dist) * n;
    Range r;
    r.anchor = k;
    r.d = round_to_step(std::max(0.0, dist + truth.bias + truth.noise + truth.excess), cfg_.resolution_m);
    if (cfg_.rssi) {
      const bool nlos = truth.link != RangeTruth::Link::Los;
      double total = cfg_.rssi_1m_dbm - 10.0 * cfg_.path_loss_exponent * std::log10(std::max(dist, 0.1)) +
                     cfg_.rssi_sigma_db * n_shadow;
      double gap = std::max(0.3, cfg_.los_gap_mean_db + cfg_.los_gap_sigma_db * n_gap);
      if (nlos) {
        total -= cfg_.nlos_loss_min_db + (cfg_.nlos_loss_max_db - cfg_.nlos_loss_min_db) * u_loss;
        gap = cfg_.nlos_gap_min_db + (cfg_.nlos_gap_max_db - cfg_.nlos_gap_min_db) * u_gap;
      }
      r.rssi = round_to_step(total, cfg_.rssi_resolution_db);
      r.fp_rssi = round_to_step(total - gap, cfg_.rssi_resolution_db);
    }
    ready_ = Ready{t, r, truth};
    return;
  }
}

}  // namespace uwbfuse::fusion::sim
