#pragma once
// Site scenarios: real layouts the paper's table-top experiment does not have (a ceiling
// office, a drone pad, a warehouse hall, a corridor, a handheld rig), each with a vehicle model,
// an IMU, TDMA ranging with NLOS, anchor-to-anchor ranges and the truth, as one event stream in
// time order. Pure (no I/O, no clocks) and deterministic for a seed: every model draws from its
// own stream derived from the seed (SplitMix64), so switching one off (the IMU, say) leaves the
// others' numbers alone. Models and parameters: docs/simulator.md, "Site scenarios".
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <utility>
#include <vector>

#include "fusion/sim/anchor_range_model.h"
#include "fusion/sim/ceiling_cart.h"
#include "fusion/sim/corridor.h"
#include "fusion/sim/drone.h"
#include "fusion/sim/hall.h"
#include "fusion/sim/handheld.h"
#include "fusion/sim/imu_model.h"
#include "fusion/sim/range_model.h"
#include "fusion/sim/site_event.h"

namespace uwbfuse::fusion::sim {

enum class SiteKind : std::uint8_t { CeilingCart, Drone, Hall, Corridor, Handheld };

// "ceiling-cart", "drone", "hall", "corridor", "handheld", in this order.
std::span<const std::string_view> site_kind_names();
std::string_view to_string(SiteKind k);
std::optional<SiteKind> parse_site_kind(std::string_view name);

struct SiteScenarioConfig {
  std::uint64_t seed = 1;
  double duration_s = 120.0;       // s; the drone's flight plan may need a little longer
  double truth_rate_hz = 50.0;     // Hz, truth events (antenna position)
  double gravity = 9.80665;        // m/s^2
  double time_resolution_s = 1e-6; // s, every stamp is rounded to it (0: not rounded)
  bool imu_enabled = true;
  Vec3 lever_arm = Vec3::Zero();   // m, the UWB antenna in the IMU body frame
  // deg, the IMU body relative to the vehicle (roll about x, pitch about y, yaw about z, applied
  // z-y-x): R_imu = R_vehicle * R_mount.
  Vec3 mount_rpy_deg = Vec3::Zero();
  ImuModelConfig imu;
  RangeModelConfig ranges;
  AnchorRangeConfig anchor_ranges;
  // The vehicle model of the scenario's kind (the others are unused).
  CeilingCartConfig cart;
  DroneConfig drone;
  HallConfig hall;
  CorridorConfig corridor;
  HandheldConfig handheld;
};

// The scenario's defaults (seed 1): docs/simulator.md lists them.
SiteScenarioConfig default_site_config(SiteKind kind);

// IMU, tag ranges and anchor ranges without noise (make_ideal of each); offsets, lever arm,
// mounting, IMU timing (offset, drops) stay.
void make_noise_free(SiteScenarioConfig& c);

class SiteScenario {
 public:
  SiteScenario(SiteKind kind, const SiteScenarioConfig& config);
  explicit SiteScenario(SiteKind kind) : SiteScenario(kind, default_site_config(kind)) {}
  ~SiteScenario();
  SiteScenario(SiteScenario&&) noexcept;
  SiteScenario& operator=(SiteScenario&&) noexcept;

  SiteKind kind() const;
  const SiteScenarioConfig& config() const;
  std::span<const Vec3> anchors() const;  // "A0", "A1", ... in this order, m
  double duration() const;                // s: no event after it
  // The true state at time t (s on the truth clock): antenna and IMU.
  TruthState truth_at(double t) const;
  // The IMU's kinematics at time t (what the ideal IMU reads, before the stamp offset).
  Kinematics imu_kinematics(double t) const;
  // Range offsets c + b_k per anchor (m), the NLOS bursts, the anchor pairs ranged.
  std::span<const double> anchor_range_offsets() const;
  std::span<const NlosBurst> nlos_bursts() const;
  std::span<const std::pair<int, int>> anchor_pairs() const;
  const Motion& motion() const;

  // The next event in time order (ties: Truth, Imu, Range, AnchorRange); false after the last.
  bool next(SiteEvent& out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace uwbfuse::fusion::sim
