#include "fusion/engine/tag_engine.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "fusion/engine/bias_slots.h"
#include "fusion/engine/mirror_guard.h"
#include "fusion/engine/range_cycle.h"
#include "fusion/engine/range_noise_scale.h"
#include "fusion/engine/recent_ranges.h"
#include "fusion/engine/track_starter.h"
#include "fusion/multilateration/robust_solver.h"
#include "fusion/smoother/node_sink.h"
#include "fusion/state/gravity_alignment.h"

namespace uwbfuse::fusion {
namespace {

namespace ml = multilateration;
constexpr double kInf = std::numeric_limits<double>::infinity();

// The first fused fix of a new track waits until its horizontal sigma is small enough, or has
// stopped shrinking (a moving tag's steady state may sit above the threshold).
struct ConvergenceLatch {
  bool done = false;
  double last = kInf;
  int checks = 0;
  void reset() { *this = ConvergenceLatch{}; }
  bool check(const Mat3& cov, double threshold) {
    const double s = std::sqrt(cov(0, 0) + cov(1, 1));
    ++checks;
    if (s < threshold || (checks > 5 && s >= last)) done = true;
    last = s;
    return done;
  }
};

// An exponentially weighted average of each range's -2 log likelihood under a filter's
// prediction (capped NIS + log S): how well that filter predicts the ranges lately.
struct RangeLoss {
  double value = std::numeric_limits<double>::quiet_NaN();
  void add(const update::RangeUpdateResult& r) {
    const double nis = r.gated ? 9.0 : std::min(r.nu * r.nu, 9.0);
    const double loss = nis + r.log_det_s;
    value = std::isnan(value) ? loss : value + 0.02 * (loss - value);  // about the last 50 ranges
  }
};

// How far to reopen a filter whose short residuals are too large: their median over the median
// of |N(0, 1)| estimates the sigma they should have had, as a multiple of the claimed one.
double reopen_factor(const engine::IntegrityMonitor& m) {
  return std::clamp(m.short_median() / engine::RangeNoiseScale::kHalfNormalMedian, 1.5, 4.0);
}

// The side of the anchors' plane a track starts on (+1: the side the normal points to).
int preferred_side(const ml::AnchorGeometry& g, const TagConfig& c) {
  if (!g.coplanar) return 0;
  switch (c.anchor_plane_side) {
    case PlaneSide::Above: return g.normal.z() >= 0.0 ? 1 : -1;
    case PlaneSide::Below: return g.normal.z() >= 0.0 ? -1 : 1;
    case PlaneSide::Floor: {
      const double s = g.signed_distance(Vec3(g.centroid.x(), g.centroid.y(), c.floor_z));
      return std::abs(s) < 1e-6 ? 0 : (s > 0.0 ? 1 : -1);
    }
  }
  return 0;
}

// Horizontal DOP of the anchors in `pr` seen from p (inf when degenerate).
double horizontal_dop(const ml::Problem& pr, const Vec3& p) {
  Mat3 N = Mat3::Zero();
  for (int i = 0; i < pr.n; ++i) {
    const Vec3 d = p - pr.anchor[i];
    const double rho = d.norm();
    if (rho < 1e-9) continue;
    const Vec3 u = d / rho;
    N += u * u.transpose();
  }
  // Offset-free horizontal DOP with the height held (what the ranges say about x, y).
  const Eigen::Matrix2d Nh = N.topLeftCorner<2, 2>();
  const double det = Nh.determinant();
  if (!(det > 1e-12)) return kInf;
  return std::sqrt(Nh.trace() / det);
}

}  // namespace

struct TagEngine::Impl {
  TagConfig cfg;
  std::vector<Vec3> anchors;
  ml::AnchorGeometry geometry;
  int side = 0;
  // m, the floor no tag goes below, when it lies well below every anchor (a frame whose z = 0 is
  // not the floor, such as anchors at z = 0 on a ceiling, then has none).
  std::optional<double> floor_z;
  EngineCounters counters;

  engine::BiasSlots slots;
  engine::RecentRanges recent;
  engine::RangeCycle cycle;
  ml::Problem last_cycle;  // the anchors of the last closed cycle (for the geometry check)
  bool have_uwb = false;
  Vec3 last_uwb = Vec3::Zero();
  double last_uwb_t = -kInf;

  filter::RangeTrack track;
  engine::MirrorGuard track_mirror;
  engine::IntegrityMonitor track_integrity;
  engine::RangeNoiseScale noise_scale;      // the track's
  engine::RangeNoiseScale imu_noise_scale;  // the IMU filter's (its innovations are its own)
  RangeLoss track_loss;
  ConvergenceLatch track_latch;

  engine::HeadingBank bank;
  engine::IntegrityMonitor imu_integrity;
  RangeLoss imu_loss;
  ConvergenceLatch imu_latch;
  double imu_start_t = -kInf;
  double imu_drop_t = -kInf;
  int disagreement = 0;
  int worse_epochs = 0;              // consecutive epochs the IMU filter predicted clearly worse
  double track_disturbed_t = -kInf;  // the track's last start, restart or reopening
  bool output_imu = false;

  update::StaticDetector detector;
  update::ZeroVelocityPolicy zupt;
  bool have_imu = false;
  ImuSample last_imu;
  long imu_count = 0;

  bool have_epoch = false;
  double last_epoch_t = 0.0;
  double reinit_t = -kInf;  // the output's last (re-)initialisation

  // Offline smoothing (fusion/smoother/node_sink.h); null in the live server. Before each
  // epoch's updates the engine keeps each filter's predicted state; after them it reports the
  // output candidates' nodes. A chain continues while the same filter runs without a jump.
  smoother::NodeSink* node_sink = nullptr;
  std::array<state::ImuState, engine::HeadingBank::kMaxHypotheses> imu_predicted{};
  filter::RangeTrack::VecN track_predicted = filter::RangeTrack::VecN::Zero();
  filter::RangeTrack::MatN track_P_predicted = filter::RangeTrack::MatN::Identity();
  filter::RangeTrack::MatN track_transition = filter::RangeTrack::MatN::Identity();
  long imu_chain_id = -1;
  int imu_chain_jumps = -1;
  int track_chain = -1;

  // The epoch's nodes: the IMU filter's (the best one, now at slot bank.best_index()) and the
  // track's; `emits`: a fused fix comes from the output's node.
  void record_epoch_nodes(double t, bool imu_node, int selected,
                          const std::array<int, engine::HeadingBank::kMaxHypotheses>& jumps, bool track_node,
                          int track_generation, bool emits) {
    if (!node_sink) return;
    if (imu_node) record_imu_node(t, bank.best(), imu_predicted[selected], jumps[selected], emits && output_imu);
    if (track_node) record_track_node(t, track_generation, emits && !output_imu);
    for (int k = 0; k < bank.size(); ++k) bank.filter(k).mark_transition();
  }

  void keep_track_prediction() {
    if (!node_sink) return;
    track_predicted = track.state_vector();
    track_P_predicted = track.covariance();
    track_transition = track.last_transition();
  }
  // The track's node at t (after its updates); `generation_before`: its generation when the
  // prediction was kept (a jump since breaks the chain).
  void record_track_node(double t, int generation_before, bool emits_fix) {
    smoother::TrackNode n;
    n.t = t;
    n.continues = track_chain == generation_before && track.generation() == generation_before;
    n.predicted = track_predicted;
    n.P_predicted = track_P_predicted;
    n.transition = track_transition;
    n.filtered = track.state_vector();
    n.P_filtered = track.covariance();
    track_chain = track.generation();
    node_sink->track_node(n, emits_fix);
  }
  // The IMU filter's node at t: `k` its index, `predicted` its state before the updates, and
  // its jumps then.
  void record_imu_node(double t, filter::ImuFilter& f, const state::ImuState& predicted, int jumps_before,
                       bool emits_fix) {
    smoother::ImuNode n;
    n.t = t;
    n.continues = imu_chain_id == f.id() && imu_chain_jumps == jumps_before && f.jumps() == jumps_before;
    n.predicted = predicted.x;
    n.P_predicted = predicted.P;
    n.transition = f.transition_since_mark();
    const state::ImuState& now = f.state();
    n.filtered = now.x;
    n.P_filtered = now.P;
    imu_chain_id = f.id();
    imu_chain_jumps = f.jumps();
    f.mark_transition();
    node_sink->imu_node(n, emits_fix);
  }

  Impl(std::span<const Vec3> a, const TagConfig& c)
      : cfg(c),
        anchors(a.begin(), a.end()),
        track_integrity(c.integrity),
        imu_integrity(c.integrity),
        detector(c.static_detector),
        zupt(c.zupt) {
    geometry = ml::AnchorGeometry::fit(anchors);
    side = preferred_side(geometry, cfg);
    if (!known_height() && !anchors.empty()) {
      double lowest = kInf;
      for (const Vec3& p : anchors) lowest = std::min(lowest, p.z());
      if (lowest - cfg.floor_z >= engine::MirrorGuard::kMinFloorClearance) floor_z = cfg.floor_z;
    }
  }

  bool known_height() const { return std::isfinite(cfg.tag_height); }

  // One range's result into a filter's supervision; the counters follow the output filter only.
  void note_range(const update::RangeUpdateResult& r, engine::IntegrityMonitor& integrity,
                  engine::RangeNoiseScale& scale, RangeLoss& loss, bool is_output, int anchor) {
    integrity.add(r.nu, r.gated);
    scale.add(r.nu, r.gated);
    loss.add(r);
    if (is_output) {
      counters.ranges_gated += r.gated;
      if (r.gated && anchor >= 0 && anchor < kCountedAnchors) ++counters.ranges_gated_by_anchor[static_cast<std::size_t>(anchor)];
      counters.ranges_downweighted += r.accepted && r.inflation > 1.0;
    }
  }

  int slot_of(int anchor) {
    if (!cfg.estimate_anchor_biases) return engine::BiasSlots::kNone;
    bool fresh = false;
    const int s = slots.slot_for(anchor, fresh);
    if (fresh) {
      if (track.initialised()) track.activate_slot(s, 0.0, cfg.init_sigma_anchor_bias);
      for (int k = 0; k < bank.size(); ++k) bank.filter(k).activate_slot(s, 0.0, cfg.init_sigma_anchor_bias);
    }
    return s;
  }

  // ---- UWB-only fix of a ranging cycle -------------------------------------------------------
  void uwb_fix(const RangeEpoch& e, const ml::Problem& pr, FixBatch& out) {
    ml::Problem group = pr;
    double t = e.t;
    const int need = 3;
    if (pr.n < std::min<int>(need, static_cast<int>(anchors.size())) || pr.n < 3) {
      if (!cycle.add(e, anchors, group, t)) return;
    }
    last_cycle = group;
    ml::RobustSolveInput in;
    for (int i = 0; i < group.n; ++i) {
      ml::WindowRange w;
      w.anchor = group.anchor[i];
      // Distinct anchors are what the solver counts; positions identify them within a cycle.
      w.anchor_index = i;
      w.d = group.d[i];
      w.sigma = cfg.uwb_fix_range_sigma;
      in.add(w);
    }
    in.tag_height = cfg.tag_height;
    in.preferred_side = side;
    // The position is this cycle's ranges' alone; the hint only picks among positions that fit
    // them equally (marked degraded): the track, else the last UWB-only fix, which could carry a
    // wrong pick on (seen on Hanyang: 4 clustered anchors, the tag behind them).
    if (track.initialised()) {
      in.has_hint = true;
      in.hint = track.position();
    } else if (have_uwb && t - last_uwb_t < 2.0) {
      in.has_hint = true;
      in.hint = last_uwb;
    }
    const ml::RobustSolution s = ml::robust_solve(in, geometry);
    if (!s.ok || s.anchors < 3) {
      ++counters.uwb_failures;
      return;
    }
    have_uwb = true;
    last_uwb = s.p;
    last_uwb_t = t;
    Fix f;
    f.t = t;
    f.source = FixSource::Uwb;
    f.p = s.p;
    f.cov = s.cov;
    if (known_height()) f.cov(2, 2) = cfg.track.height_sigma * cfg.track.height_sigma;
    widen_for_geometry(f);
    const double hdop = s.dop.ok ? s.dop.hdop : horizontal_dop(group, s.p);
    const bool degraded = !(std::sqrt(f.cov(0, 0) + f.cov(1, 1)) <= cfg.quality_max_sigma) ||
                          !(hdop <= cfg.quality_max_hdop) || s.mirror_tie || geometry.collinear;
    f.quality = degraded ? FixQuality::Degraded : FixQuality::Ok;
    out.push(f);
  }

  // ---- the range-only track ------------------------------------------------------------------
  engine::TrackStartInput start_input(double t, bool restart) const {
    engine::TrackStartInput in;
    in.t = t;
    in.window = 0.4;
    in.previous = &track;
    in.hint_previous = restart;
    in.tag_height = cfg.tag_height;
    in.preferred_side = side;
    in.sigma_c = cfg.estimate_range_offset ? cfg.init_sigma_range_offset : 0.0;
    in.sigma_b = cfg.init_sigma_anchor_bias;
    in.slots = slots.size();
    in.sigma_velocity = cfg.track.init_sigma_velocity;
    in.sigma_vertical_velocity = cfg.track.init_sigma_vertical_velocity;
    return in;
  }

  bool try_start_track(double t) {
    const engine::TrackStart s = engine::start_track(start_input(t, false), recent, anchors, geometry);
    if (!s.ok || s.fix.anchors < 3 || s.fix.scale > 3.0) return false;
    track.initialise(t, s.x, s.P, cfg.track);
    track_mirror.start(geometry, track.position(), floor_z);
    track_integrity.clear();
    track_latch.reset();
    ++counters.track_starts;
    reinit_t = t;
    track_disturbed_t = t;
    return true;
  }

  void restart_track(double t) {
    const engine::TrackStart s = engine::start_track(start_input(t, true), recent, anchors, geometry);
    if (s.ok && s.fix.anchors >= 3) {
      track.initialise(t, s.x, s.P, cfg.track);
      track_mirror.start(geometry, track.position(), floor_z);
      ++counters.track_starts;
    } else {
      track.reopen(cfg.track.init_sigma_velocity, cfg.track.init_sigma_velocity);
      ++counters.track_reopens;
    }
    track_integrity.clear();
    track_disturbed_t = t;
    if (!output_imu) reinit_t = t;
  }

  update::RangeObservation observation(const RangeEpoch& e, int i, const ml::Problem& pr, int slot) const {
    update::RangeObservation o;
    o.anchor = pr.anchor[i];
    o.slot = slot;
    o.d = pr.d[i];
    o.t = e.t;
    const double k = cfg.range_sigma_per_m * o.d;
    o.sigma = std::sqrt(cfg.range_sigma * cfg.range_sigma + k * k) *
              update::first_path_inflation(e.ranges[i].rssi, e.ranges[i].fp_rssi, cfg.robust);
    return o;
  }

  // ---- the UWB/IMU bank ------------------------------------------------------------------------
  bool attitude_prior(filter::AttitudePrior& a) const {
    if (!detector.full()) return false;
    const Vec3 f = detector.mean_acc();
    const double g = cfg.imu.gravity;
    const double dev = std::abs(f.norm() - g);
    if (dev > 2.0 || detector.mean_gyro().norm() > 1.0) return false;
    a.q = state::attitude_from_gravity(f, 0.0);
    a.sigma_tilt = std::min(2.0 * state::kDeg + std::atan((dev + detector.acc_spread()) / g), 20.0 * state::kDeg);
    a.sigma_yaw = 180.0 / std::max(cfg.heading.hypotheses, 1) * 0.75 * state::kDeg;
    if (cfg.heading.hypotheses <= 1) a.sigma_yaw = 180.0 * state::kDeg;
    if (detector.is_static()) {
      a.gyro_bias = detector.mean_gyro();
      a.sigma_gyro_bias = 0.2 * state::kDeg;
    }
    return true;
  }

  void start_bank(double t) {
    filter::AttitudePrior a;
    if (!attitude_prior(a)) return;
    bank.initialise(last_imu.t, track, slots.size(), a, cfg.imu, cfg.heading, geometry);
    for (int k = 0; k < bank.size(); ++k) bank.filter(k).track_transition(node_sink != nullptr);
    bank.add_imu(last_imu);
    bank.propagate_to(t);
    imu_integrity.clear();
    imu_noise_scale = engine::RangeNoiseScale{};
    imu_loss = track_loss;
    imu_latch.reset();
    imu_start_t = t;
    disagreement = 0;
    ++counters.imu_starts;
  }

  void drop_bank(double t) {
    if (!bank.active()) return;
    bank.clear();
    imu_drop_t = t;
    ++counters.imu_drops;
    if (output_imu) reinit_t = t;  // the output jumps to the track
    output_imu = false;
  }

  // The IMU filter and the track must agree within their uncertainties (in 3D: a filter on the
  // wrong side of coplanar anchors agrees horizontally).
  bool disagrees(double t) {
    filter::ImuFilter& f = bank.best();
    const Vec3 d = f.antenna_position_at(t) - track.position();
    const Mat3 S = f.antenna_covariance_at(t) + track.position_cov();
    const Eigen::LDLT<Mat3> l(S);
    return l.info() == Eigen::Success && d.dot(l.solve(d)) > core::kChi2_999[3];
  }

  bool imu_usable(double t) const {
    return cfg.use_imu && have_imu && t - last_imu.t <= cfg.imu_timeout;
  }

  // ---- output -------------------------------------------------------------------------------
  // Anchors on a line say nothing about the angle about it: the tag may be anywhere on a circle
  // about the line (the floor side keeps about half of it), and an EKF linearised at one point
  // of that circle believes the rest is excluded. A fix's covariance must say so however the
  // filter got there: across the line (in the plane perpendicular to it) its variance is
  // raised to at least (radius x collinear_angle_sigma)^2 in every direction.
  void widen_for_geometry(Fix& f) const {
    double radius = 0.0;
    geometry.lateral(f.p, radius);
    if (radius <= 0.0) return;
    const double floor = radius * cfg.collinear_angle_sigma;
    const Vec3& a = geometry.axis;
    const Mat3 across = Mat3::Identity() - a * a.transpose();
    // The smallest variance across the line, raised to the floor along both directions.
    const Eigen::SelfAdjointEigenSolver<Mat3> es(across * f.cov * across + a * a.transpose() * 1e6);
    for (int k = 0; k < 2; ++k) {
      const Vec3 u = es.eigenvectors().col(k);
      const double now = u.dot(f.cov * u);
      if (now < floor * floor) f.cov += (floor * floor - now) * u * u.transpose();
    }
  }

  FixQuality quality(double t, const Fix& f) const {
    if (t - reinit_t < cfg.reinit_hold) return FixQuality::Reinit;
    if (geometry.collinear) return FixQuality::Degraded;
    const double s = std::sqrt(f.cov(0, 0) + f.cov(1, 1));
    if (!(s <= cfg.quality_max_sigma)) return FixQuality::Degraded;
    if (last_cycle.n > 0 && !(horizontal_dop(last_cycle, f.p) <= cfg.quality_max_hdop)) return FixQuality::Degraded;
    return FixQuality::Ok;
  }

  // The track is a reference only while it is itself settled: not just (re)started or reopened.
  bool track_settled(double t) const {
    return track.initialised() && t - track_disturbed_t >= cfg.imu_retry && !track_integrity.inconsistent();
  }

  // The IMU filter is the output while it is sound and predicts the ranges about as well as the
  // track; it hands over to the track only when a settled track does clearly better for a while.
  void choose_output(double t) {
    const bool was = output_imu;
    bool want = false;
    if (bank.active() && t - imu_start_t >= 0.5 && !imu_integrity.lost() && !std::isnan(imu_loss.value)) {
      const bool reference = track_settled(t) && !std::isnan(track_loss.value);
      if (!reference) {
        want = true;
      } else if (was) {
        worse_epochs = imu_loss.value > track_loss.value + cfg.imu_loss_margin ? worse_epochs + 1 : 0;
        want = worse_epochs < cfg.imu_disagreement_epochs;
      } else {
        want = imu_loss.value <= track_loss.value;
      }
    }
    if (want != was) worse_epochs = 0;
    output_imu = want;
    if (was != output_imu) {
      (output_imu ? imu_latch : track_latch).done = true;  // both filters have been running
    }
  }
};

TagEngine::TagEngine(std::span<const Vec3> anchors, const TagConfig& config)
    : impl_(std::make_unique<Impl>(anchors, config)) {}
TagEngine::~TagEngine() = default;
TagEngine::TagEngine(TagEngine&&) noexcept = default;
TagEngine& TagEngine::operator=(TagEngine&&) noexcept = default;

const EngineCounters& TagEngine::counters() const { return impl_->counters; }
bool TagEngine::imu_output() const { return impl_->output_imu; }

void TagEngine::set_node_sink(smoother::NodeSink* sink) {
  impl_->node_sink = sink;
  if (sink) sink->set_lever_arm(impl_->cfg.imu.lever_arm);
}

RangeOffsetEstimate TagEngine::range_offset() const {
  Impl& m = *impl_;
  RangeOffsetEstimate r;
  if (!m.cfg.estimate_range_offset) return r;
  if (m.output_imu && m.bank.active()) {
    const state::ImuState& s = m.bank.best().state_unsettled();
    r = {true, s.x.c, std::sqrt(s.P(state::kC, state::kC))};
  } else if (m.track.initialised()) {
    r = {true, m.track.state_vector()(filter::RangeTrack::kC),
         std::sqrt(m.track.covariance()(filter::RangeTrack::kC, filter::RangeTrack::kC))};
  }
  return r;
}

AnchorBiasEstimate TagEngine::anchor_biases() const {
  Impl& m = *impl_;
  AnchorBiasEstimate r;
  if (!m.cfg.estimate_anchor_biases || !m.track.initialised()) return r;
  r.n = std::min(static_cast<int>(m.anchors.size()), kMaxAnchors);
  for (int a = 0; a < r.n; ++a) {
    const int s = m.slots.slot_of(a);
    if (s < 0) continue;
    r.has[a] = true;
    if (m.output_imu && m.bank.active()) {
      const state::ImuState& st = m.bank.best().state_unsettled();
      r.b[a] = st.x.b(s);
      r.sigma[a] = std::sqrt(st.P(state::kB + s, state::kB + s));
    } else {
      r.b[a] = m.track.state_vector()(filter::RangeTrack::kB + s);
      r.sigma[a] = std::sqrt(m.track.covariance()(filter::RangeTrack::kB + s, filter::RangeTrack::kB + s));
    }
  }
  return r;
}

FixBatch TagEngine::add_imu(const ImuSample& s) {
  Impl& m = *impl_;
  FixBatch out;
  if (!std::isfinite(s.t) || !s.acc.allFinite() || !s.gyro.allFinite() || (m.have_imu && s.t < m.last_imu.t)) {
    ++m.counters.bad_imu;
    return out;
  }
  if (m.have_imu && s.t - m.last_imu.t > m.cfg.imu_timeout) {
    // The IMU went away and came back: the filter's inertial state is stale; start over.
    m.drop_bank(s.t);
    m.detector.clear();
  }
  m.detector.push(s.acc, s.gyro);
  m.last_imu = s;
  m.have_imu = true;
  ++m.imu_count;
  if (!m.cfg.use_imu) return out;
  const bool due = m.zupt.due(m.imu_count, m.detector);
  bool stop_confirmed = false;  // the output-candidate IMU filter applied v = 0
  if (m.bank.active()) {
    m.bank.add_imu(s);
    if (due)
      for (int k = 0; k < m.bank.size(); ++k) {
        filter::ImuFilter& f = m.bank.filter(k);
        const bool record = m.node_sink && k == m.bank.best_index();  // a static update is a node too
        const int jumps = f.jumps();
        if (record) m.imu_predicted[k] = f.state();
        const bool applied = f.update_zero_velocity(m.zupt, m.detector);
        if (applied && record) m.record_imu_node(s.t, f, m.imu_predicted[k], jumps, false);
        if (applied && k == m.bank.best_index()) {
          stop_confirmed = true;
          if (m.output_imu) ++m.counters.zupts;
        }
      }
  }
  // The track cannot feel a stop; the IMU can. A still IMU is not enough: a smooth acceleration
  // is still to it as well. So the track is stopped only when the IMU filter found its world
  // acceleration near zero, or, without one, when the track itself is nearly at rest.
  if (due && m.detector.is_static() && m.track.initialised() &&
      (stop_confirmed || (!m.bank.active() && m.track.velocity().norm() < m.cfg.zupt.max_speed))) {
    m.track.predict(std::max(s.t, m.track.time()));
    m.keep_track_prediction();
    const int generation = m.track.generation();
    const bool applied = m.track.update_zero_velocity().accepted;
    if (applied && !m.output_imu) ++m.counters.zupts;
    if (applied && m.node_sink) m.record_track_node(m.track.time(), generation, false);
  }
  return out;
}

FixBatch TagEngine::add_ranges(const RangeEpoch& e) {
  Impl& m = *impl_;
  FixBatch out;
  ml::Problem pr;
  if (!std::isfinite(e.t) || (m.have_epoch && e.t < m.last_epoch_t) ||
      ml::gather(m.anchors, e, pr) != ml::Status::Ok || pr.n == 0) {
    ++m.counters.bad_epochs;
    return out;
  }
  m.have_epoch = true;
  m.last_epoch_t = e.t;

  std::array<update::RangeObservation, kMaxAnchors> obs;
  for (int i = 0; i < pr.n; ++i) {
    obs[i] = m.observation(e, i, pr, m.slot_of(e.ranges[i].anchor));
    m.recent.add({e.t, e.ranges[i].anchor, obs[i].slot, obs[i].d, obs[i].sigma});
  }
  m.uwb_fix(e, pr, out);

  // The range-only track.
  bool track_updated = false;
  const int track_generation = m.track.generation();
  if (!m.track.initialised()) {
    m.try_start_track(e.t);
  } else {
    m.track.predict(e.t);
    m.keep_track_prediction();
    for (int i = 0; i < pr.n; ++i) {
      update::RangeObservation o = obs[i];
      o.sigma *= m.noise_scale.scale();
      m.note_range(m.track.update_range(o, m.cfg.robust, m.cfg.iterated), m.track_integrity, m.noise_scale,
                   m.track_loss, !m.output_imu, e.ranges[i].anchor);
    }
    if (m.known_height()) m.track.update_height(m.cfg.tag_height);
    if (m.track_mirror.active()) {
      const Vec3& n = m.geometry.normal;
      const double var_s = n.dot(m.track.position_cov() * n);
      const double var_vn = n.dot(m.track.covariance().block<3, 3>(filter::RangeTrack::kV, filter::RangeTrack::kV) * n);
      if (m.track_mirror.check(e.t, m.track.position(), m.track.velocity(), var_s, var_vn).reflect) {
        m.track.reflect(n, m.geometry.centroid);
      }
    }
    track_updated = true;
    if (m.track_integrity.lost()) {
      m.restart_track(e.t);
    } else if (m.track_integrity.inconsistent()) {
      const double k = reopen_factor(m.track_integrity);
      m.track.reopen(k * std::sqrt(m.track.position_cov().topLeftCorner<2, 2>().trace() / 2.0),
                     k * std::sqrt(m.track.covariance().block<2, 2>(filter::RangeTrack::kV, filter::RangeTrack::kV).trace() / 2.0));
      m.track_integrity.clear();
      m.track_disturbed_t = e.t;
      ++m.counters.track_reopens;
    }
  }

  // The UWB/IMU bank.
  int imu_selected = -1;  // the best filter's index during this epoch (the smoother's)
  std::array<int, engine::HeadingBank::kMaxHypotheses> imu_jumps{};
  if (m.bank.active() && !m.imu_usable(e.t)) m.drop_bank(e.t);
  if (m.bank.active()) {
    m.bank.propagate_to(e.t);
    if (m.node_sink)
      for (int k = 0; k < m.bank.size(); ++k) {
        m.imu_predicted[k] = m.bank.filter(k).state();
        imu_jumps[k] = m.bank.filter(k).jumps();
      }
    for (int i = 0; i < pr.n; ++i) {
      update::RangeObservation o = obs[i];
      o.sigma *= m.imu_noise_scale.scale();
      m.note_range(m.bank.update_range(o, m.cfg.robust, m.cfg.iterated), m.imu_integrity, m.imu_noise_scale,
                   m.imu_loss, m.output_imu, e.ranges[i].anchor);
    }
    if (m.known_height())
      for (int k = 0; k < m.bank.size(); ++k) m.bank.filter(k).update_height(m.cfg.tag_height, m.cfg.track.height_sigma);
    m.bank.keep_sides(e.t);
    // A trusted IMU filter is the better witness of the side (its vertical channel is the
    // accelerometer's): a track on the other side follows it.
    if (m.output_imu && m.track_mirror.active() && m.bank.guard(m.bank.best_index()).side() != m.track_mirror.side() &&
        !m.imu_integrity.inconsistent()) {
      const double s_imu = m.geometry.signed_distance(m.bank.best().antenna_position());
      if (std::abs(s_imu) > engine::MirrorGuard::kBand) {
        m.track.reflect(m.geometry.normal, m.geometry.centroid);
        m.track_mirror.set_side(m.bank.guard(m.bank.best_index()).side());
      }
    }
    m.bank.end_epoch(imu_selected);
    // Only a disagreement in which the IMU filter predicts the ranges worse counts against it.
    const bool imu_worse = !(m.imu_loss.value < m.track_loss.value);
    m.disagreement = !m.track_settled(e.t) || !imu_worse || !m.disagrees(e.t) ? 0 : m.disagreement + 1;
    if (m.imu_integrity.lost() || m.disagreement > m.cfg.imu_disagreement_epochs) {
      m.drop_bank(e.t);
    } else if (m.imu_integrity.inconsistent()) {
      const double k = reopen_factor(m.imu_integrity);
      for (int j = 0; j < m.bank.size(); ++j) {
        filter::ImuFilter& f = m.bank.filter(j);
        const state::ErrMat& P = f.state().P;
        f.reopen(k * std::sqrt(P.block<2, 2>(state::kP, state::kP).trace() / 2.0),
                 k * std::sqrt(P.block<2, 2>(state::kV, state::kV).trace() / 2.0));
      }
      m.imu_integrity.clear();
    }
  } else if (m.imu_usable(e.t) && track_updated && e.t - m.imu_drop_t >= m.cfg.imu_retry &&
             std::sqrt(m.track.position_cov().topLeftCorner<2, 2>().trace()) < 0.5 && !m.track_integrity.lost()) {
    m.start_bank(e.t);
  }

  // The fused fix.
  m.choose_output(e.t);
  const bool imu_node = m.node_sink && imu_selected >= 0 && m.bank.active();
  const bool track_node = m.node_sink && track_updated && m.track.initialised();
  Fix f;
  f.t = e.t;
  f.source = FixSource::Fused;
  if (m.output_imu) {
    filter::ImuFilter& b = m.bank.best();
    f.p = b.antenna_position_at(e.t);
    f.cov = b.antenna_covariance_at(e.t);
    f.v = b.state_unsettled().x.v;
    if (!m.imu_latch.check(f.cov, m.cfg.output_sigma)) {
      m.record_epoch_nodes(e.t, imu_node, imu_selected, imu_jumps, track_node, track_generation, false);
      return out;
    }
  } else if (m.track.initialised()) {
    f.p = m.track.position();
    f.cov = m.track.position_cov();
    f.v = m.track.velocity();
    if (!m.track_latch.check(f.cov, m.cfg.output_sigma)) {
      m.record_epoch_nodes(e.t, imu_node, imu_selected, imu_jumps, track_node, track_generation, false);
      return out;
    }
  } else {
    m.record_epoch_nodes(e.t, imu_node, imu_selected, imu_jumps, track_node, track_generation, false);
    return out;
  }
  m.record_epoch_nodes(e.t, imu_node, imu_selected, imu_jumps, track_node, track_generation, true);
  m.widen_for_geometry(f);
  f.quality = m.quality(e.t, f);
  out.push(f);
  return out;
}

std::optional<Fix> TagEngine::preview_ranges(const RangeEpoch& e) const {
  const Impl& m = *impl_;
  ml::Problem pr;
  if (!std::isfinite(e.t) || !m.have_epoch || e.t <= m.last_epoch_t || ml::gather(m.anchors, e, pr) != ml::Status::Ok ||
      pr.n == 0)
    return std::nullopt;
  // The epoch's ranges into a copy of a filter, as add_ranges does; ranges to an anchor the
  // filters have no bias state for yet wait for the real update.
  auto update_ranges = [&](auto& filter, const engine::RangeNoiseScale& scale) {
    for (int i = 0; i < pr.n; ++i) {
      int slot = engine::BiasSlots::kNone;
      if (m.cfg.estimate_anchor_biases) {
        slot = m.slots.slot_of(e.ranges[i].anchor);
        if (slot < 0) continue;
      }
      update::RangeObservation o = m.observation(e, i, pr, slot);
      o.sigma *= scale.scale();
      filter.update_range(o, m.cfg.robust, m.cfg.iterated);
    }
  };
  Fix f;
  f.t = e.t;
  f.source = FixSource::Fused;
  if (m.output_imu && m.bank.active()) {
    if (!m.imu_latch.done) return std::nullopt;
    filter::ImuFilter b = m.bank.best();
    b.propagate_to(e.t);
    update_ranges(b, m.imu_noise_scale);
    if (m.known_height()) b.update_height(m.cfg.tag_height, m.cfg.track.height_sigma);
    f.p = b.antenna_position_at(e.t);
    f.cov = b.antenna_covariance_at(e.t);
    f.v = b.state_unsettled().x.v;
  } else if (m.track.initialised()) {
    if (!m.track_latch.done) return std::nullopt;
    filter::RangeTrack tr = m.track;
    tr.predict(e.t);
    update_ranges(tr, m.noise_scale);
    if (m.known_height()) tr.update_height(m.cfg.tag_height);
    f.p = tr.position();
    f.cov = tr.position_cov();
    f.v = tr.velocity();
  } else {
    return std::nullopt;
  }
  m.widen_for_geometry(f);
  f.quality = m.quality(e.t, f);
  return f;
}

}  // namespace uwbfuse::fusion
