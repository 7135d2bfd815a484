#include "fusion/sim/anchor_range_model.h"

#include <algorithm>
#include <cmath>

#include "fusion/sim/rounding.h"

namespace uwbfuse::fusion::sim {

void make_ideal(AnchorRangeConfig& c) {
  c.sigma_m = 0.0;
  c.nlos_probability = 0.0;
  c.dropout_probability = 0.0;
  c.resolution_m = 0.0;
}

AnchorRangeModel::AnchorRangeModel(const AnchorRangeConfig& config, std::vector<Vec3> anchors,
                                   std::vector<std::pair<int, int>> pairs, double t_end, double time_resolution,
                                   std::uint64_t seed)
    : cfg_(config), anchors_(std::move(anchors)), t_end_(t_end), res_(time_resolution), rng_(seed) {
  for (const auto& [i, j] : pairs)
    if ((anchors_[i] - anchors_[j]).norm() <= cfg_.max_range_m) pairs_.emplace_back(i, j);
  if (cfg_.enabled) advance();
}

void AnchorRangeModel::take(SiteEvent& ev) {
  ev.kind = SiteEvent::Kind::AnchorRange;
  ev.t = ready_->first;
  ev.anchor_range = ready_->second;
  advance();
}

void AnchorRangeModel::advance() {
  ready_.reset();
  if (pairs_.empty()) return;
  const auto P = static_cast<std::uint64_t>(pairs_.size());
  while (true) {
    const std::uint64_t j = slot_++;
    const double t = round_to_step(cfg_.first_slot_s + static_cast<double>(j / P) / cfg_.rate_hz +
                                  static_cast<double>(j % P) / (static_cast<double>(P) * cfg_.rate_hz),
                              res_);
    if (t > t_end_) return;
    const double u_drop = rng_.uniform();
    const double n = rng_.normal();
    const double u_nlos = rng_.uniform();
    const double e_nlos = rng_.exponential(cfg_.nlos_mean_m);
    if (u_drop < cfg_.dropout_probability) continue;
    const auto [a, b] = pairs_[j % P];
    InterAnchor r;
    r.from = a;
    r.to = b;
    r.nlos = u_nlos < cfg_.nlos_probability;
    const double d = (anchors_[a] - anchors_[b]).norm() + cfg_.common_bias_m + cfg_.sigma_m * n +
                     (r.nlos ? e_nlos : 0.0);
    r.d = round_to_step(std::max(0.0, d), cfg_.resolution_m);
    ready_ = std::make_pair(t, r);
    return;
  }
}

}  // namespace uwbfuse::fusion::sim
