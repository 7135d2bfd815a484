#pragma once
// DW1000-style two-way ranging of one tag to its anchors, one anchor at a time (TDMA): anchor k of
// N is ranged at first_slot + n / rate + k / (N rate), each range with its own stamp. Each range
//   d = |antenna - a_k| + c + b_k + n * (sigma + sigma_per_m * |antenna - a_k|) + excess
// with c the tag's common offset, b_k a per-anchor offset drawn once, n ~ N(0, 1), and a positive
// NLOS excess for single outliers (min + Exp(mean)) and for bursts (a rack in the way: one anchor,
// a fixed excess for a while). Dropouts at random and beyond the radio's reach. rssi / fp_rssi
// (dBm): log-distance path loss; the first path is a few dB below the total in line of sight and
// 6-15 dB below when the direct path is blocked. Parameters, units, defaults: docs/simulator.md.
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "fusion/sim/random.h"
#include "fusion/sim/site_event.h"

namespace uwbfuse::fusion::sim {

struct RangeModelConfig {
  double rate_hz = 10.0;         // Hz per anchor
  double first_slot_s = 0.005;   // s, stamp of the first range (anchor 0)
  double sigma_m = 0.025;        // m, white noise of a short range
  double sigma_per_m = 0.001;    // m of sigma per m of distance
  double common_offset_m = 0.05;       // m, c: the tag's antenna-delay error, on every range
  double anchor_bias_min_m = -0.02;    // m, b_k ~ U(min, max) per anchor and seed
  double anchor_bias_max_m = 0.02;
  double outlier_probability = 0.02;   // per range, outside bursts
  double outlier_min_m = 0.10;         // m, excess = min + Exp(mean)
  double outlier_mean_m = 0.30;        // m
  double burst_rate_hz = 0.0;          // bursts per second of the run (each on one anchor)
  double burst_min_s = 0.5, burst_max_s = 3.0;                // s, duration ~ U
  double burst_excess_min_m = 0.3, burst_excess_max_m = 2.0;  // m, excess of a burst ~ U
  double burst_jitter_m = 0.05;        // m, sigma of the excess from range to range in a burst
  double dropout_probability = 0.02;   // per range
  double max_range_m = 60.0;           // m: no reply beyond
  double dropout_ramp_start_m = 40.0;  // m: dropout grows linearly from here to 1 at max_range_m
  double resolution_m = 0.001;         // m, reported resolution (0: not rounded)
  bool rssi = true;                    // write rssi and fp_rssi
  double rssi_1m_dbm = -78.0;          // dBm, total power at 1 m in line of sight
  double path_loss_exponent = 1.7;     // indoors, line of sight
  double rssi_sigma_db = 1.0;          // dB, shadowing per range
  double los_gap_mean_db = 2.5, los_gap_sigma_db = 0.8;   // dB, rssi - fp_rssi in LOS (>= 0.3)
  double nlos_gap_min_db = 6.0, nlos_gap_max_db = 15.0;   // dB, rssi - fp_rssi in NLOS ~ U
  double nlos_loss_min_db = 2.0, nlos_loss_max_db = 8.0;  // dB, extra loss of the total ~ U
  double rssi_resolution_db = 0.01;    // dB
};

// No white noise, NLOS, dropouts or rounding; the offsets c and b_k stay.
void make_ideal(RangeModelConfig& c);

// One NLOS burst: anchor `anchor` is blocked on [t0, t1) with excess about `excess` m.
struct NlosBurst {
  double t0 = 0.0, t1 = 0.0;
  int anchor = 0;
  double excess = 0.0;
};

class RangeModel {
 public:
  using AntennaAt = std::function<Vec3(double)>;
  // t_end: s, last stamp; time_resolution: s (0: not rounded).
  RangeModel(const RangeModelConfig& config, std::vector<Vec3> anchors, AntennaAt antenna, double t_end,
             double time_resolution, std::uint64_t seed);

  bool done() const { return !ready_; }
  double next_t() const { return ready_->t; }
  // Fills t, range and range_truth of an event of Kind::Range.
  void take(SiteEvent& ev);

  double common_offset() const { return cfg_.common_offset_m; }
  const std::vector<double>& anchor_offsets() const { return bias_; }  // c + b_k, m
  const std::vector<NlosBurst>& bursts() const { return bursts_; }
  // The stamp of TDMA slot j (anchor j mod N), s.
  double slot_time(std::uint64_t j) const;

 private:
  void advance();
  const NlosBurst* burst_at(int anchor, double t) const;

  RangeModelConfig cfg_;
  std::vector<Vec3> anchors_;
  AntennaAt antenna_;
  double t_end_, res_;
  Rng rng_;
  std::vector<double> bias_;
  std::vector<NlosBurst> bursts_;
  std::uint64_t slot_ = 0;
  struct Ready {
    double t;
    Range range;
    RangeTruth truth;
  };
  std::optional<Ready> ready_;
};

}  // namespace uwbfuse::fusion::sim
