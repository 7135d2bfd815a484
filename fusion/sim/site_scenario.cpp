#include "fusion/sim/site_scenario.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "fusion/sim/random.h"
#include "fusion/sim/rounding.h"

namespace uwbfuse::fusion::sim {
namespace {

constexpr std::array<std::string_view, 5> kNames{"ceiling-cart", "drone", "hall", "corridor", "handheld"};

// Per-model stream seeds: the user seed mixed with a tag per model.
std::uint64_t stream(std::uint64_t seed, std::uint64_t tag) { return splitmix64(seed ^ tag); }
constexpr std::uint64_t kMotionStream = 0x6d6f74696f6e0000ull;
constexpr std::uint64_t kImuStream = 0x696d750000000000ull;
constexpr std::uint64_t kRangeStream = 0x72616e6765000000ull;
constexpr std::uint64_t kAnchorStream = 0x616e63686f720000ull;


// The IMU sits on the vehicle with a small fixed rotation.
class MountedMotion : public Motion {
 public:
  MountedMotion(std::unique_ptr<Motion> inner, const Mat3& mount) : inner_(std::move(inner)), mount_(mount) {}
  JetPose pose(const Jet& t) const override {
    JetPose p = inner_->pose(t);
    p.R = p.R * mount_;
    return p;
  }
  double rotor_speed(double t) const override { return inner_->rotor_speed(t); }

 private:
  std::unique_ptr<Motion> inner_;
  Mat3 mount_;
};

Mat3 rot_rpy_deg(const Vec3& rpy) {
  const double d = std::numbers::pi / 180.0;
  return (Eigen::AngleAxisd(rpy.z() * d, Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y() * d, Vec3::UnitY()) *
          Eigen::AngleAxisd(rpy.x() * d, Vec3::UnitX()))
      .toRotationMatrix();
}

Site site_of(SiteKind k) {
  switch (k) {
    case SiteKind::CeilingCart: return ceiling_cart_site();
    case SiteKind::Drone: return drone_site();
    case SiteKind::Hall: return hall_site();
    case SiteKind::Corridor: return corridor_site();
    case SiteKind::Handheld: return handheld_site();
  }
  return {};
}

// The vehicle model, and the run's real duration (the drone's plan may need more).
std::unique_ptr<Motion> motion_of(SiteKind k, const SiteScenarioConfig& c, double& duration) {
  const std::uint64_t seed = stream(c.seed, kMotionStream);
  duration = c.duration_s;
  switch (k) {
    case SiteKind::CeilingCart: return ceiling_cart_motion(c.cart, duration, seed);
    case SiteKind::Drone: {
      auto m = std::make_unique<DroneMotion>(c.drone, duration, c.gravity, seed);
      duration = std::max(duration, m->duration());
      return m;
    }
    case SiteKind::Hall: return hall_motion(c.hall, duration, seed);
    case SiteKind::Corridor: return std::make_unique<CorridorMotion>(c.corridor, duration, seed);
    case SiteKind::Handheld: return std::make_unique<HandheldMotion>(c.handheld, seed);
  }
  return nullptr;
}

}  // namespace

std::span<const std::string_view> site_kind_names() { return kNames; }
std::string_view to_string(SiteKind k) { return kNames[static_cast<std::size_t>(k)]; }
std::optional<SiteKind> parse_site_kind(std::string_view name) {
  for (std::size_t i = 0; i < kNames.size(); ++i)
    if (kNames[i] == name) return static_cast<SiteKind>(i);
  return std::nullopt;
}

void make_noise_free(SiteScenarioConfig& c) {
  make_ideal(c.imu);
  make_ideal(c.ranges);
  make_ideal(c.anchor_ranges);
}

struct SiteScenario::Impl {
  SiteKind kind;
  SiteScenarioConfig cfg;
  Site site;
  double duration = 0.0;
  std::unique_ptr<Motion> motion;
  std::optional<ImuModel> imu;
  std::optional<RangeModel> ranges;
  std::optional<AnchorRangeModel> anchor_ranges;
  std::uint64_t k_truth = 0;

  Impl(SiteKind k, const SiteScenarioConfig& c) : kind(k), cfg(c), site(site_of(k)) {
    motion = std::make_unique<MountedMotion>(motion_of(k, cfg, duration), rot_rpy_deg(cfg.mount_rpy_deg));
    if (cfg.imu_enabled)
      imu.emplace(cfg.imu, *motion, cfg.gravity, duration, cfg.time_resolution_s, stream(cfg.seed, kImuStream));
    ranges.emplace(
        cfg.ranges, site.anchors, [this](double t) { return truth_at(t).p; }, duration, cfg.time_resolution_s,
        stream(cfg.seed, kRangeStream));
    anchor_ranges.emplace(cfg.anchor_ranges, site.anchors, line_of_sight_pairs(site), duration,
                          cfg.time_resolution_s, stream(cfg.seed, kAnchorStream));
  }

  TruthState truth_at(double t) const {
    const Kinematics k = motion->at(t);
    TruthState s;
    s.imu_p = k.p;
    s.imu_v = k.v;
    s.R = k.R;
    s.omega_b = k.omega_b;
    // The antenna is rigidly on the body: p + R l, velocity v + dR/dt l.
    s.p = k.p + k.R * cfg.lever_arm;
    s.v = k.v + k.R_dot * cfg.lever_arm;
    return s;
  }

  double truth_t() const { return round_to_step(static_cast<double>(k_truth) / cfg.truth_rate_hz, cfg.time_resolution_s); }
};

SiteScenario::SiteScenario(SiteKind kind, const SiteScenarioConfig& config)
    : impl_(std::make_unique<Impl>(kind, config)) {}
SiteScenario::~SiteScenario() = default;
SiteScenario::SiteScenario(SiteScenario&&) noexcept = default;
SiteScenario& SiteScenario::operator=(SiteScenario&&) noexcept = default;

SiteKind SiteScenario::kind() const { return impl_->kind; }
const SiteScenarioConfig& SiteScenario::config() const { return impl_->cfg; }
std::span<const Vec3> SiteScenario::anchors() const { return impl_->site.anchors; }
double SiteScenario::duration() const { return impl_->duration; }
TruthState SiteScenario::truth_at(double t) const { return impl_->truth_at(t); }
Kinematics SiteScenario::imu_kinematics(double t) const { return impl_->motion->at(t); }
std::span<const double> SiteScenario::anchor_range_offsets() const { return impl_->ranges->anchor_offsets(); }
std::span<const NlosBurst> SiteScenario::nlos_bursts() const { return impl_->ranges->bursts(); }
std::span<const std::pair<int, int>> SiteScenario::anchor_pairs() const { return impl_->anchor_ranges->pairs(); }
const Motion& SiteScenario::motion() const { return *impl_->motion; }

bool SiteScenario::next(SiteEvent& out) {
  Impl& m = *impl_;
  constexpr double kNone = std::numeric_limits<double>::infinity();
  const double tt = m.truth_t() <= m.duration ? m.truth_t() : kNone;
  const double ti = m.imu && !m.imu->done() ? m.imu->next_t() : kNone;
  const double tr = !m.ranges->done() ? m.ranges->next_t() : kNone;
  const double ta = !m.anchor_ranges->done() ? m.anchor_ranges->next_t() : kNone;
  const double t = std::min({tt, ti, tr, ta});
  if (t == kNone) return false;
  out = SiteEvent{};
  if (tt == t) {
    out.kind = SiteEvent::Kind::Truth;
    out.t = t;
    out.truth = m.truth_at(t);
    ++m.k_truth;
  } else if (ti == t) {
    const ImuModel::Sample s = m.imu->take();
    out.kind = SiteEvent::Kind::Imu;
    out.t = t;
    out.imu = s.imu;
    out.imu_true_t = s.true_t;
  } else if (tr == t) {
    m.ranges->take(out);
  } else {
    m.anchor_ranges->take(out);
  }
  return true;
}

}  // namespace uwbfuse::fusion::sim
