#include "fusion/engine/tag_engine.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "fusion/ekf/gravity_alignment.h"
#include "fusion/ekf/range_offset.h"
#include "fusion/multilateration/solver.h"
#include "fusion/smoother/node_sink.h"
#include "fusion/rangeonly/range_cycle.h"
#include "fusion/rangeonly/range_only_filter.h"

namespace uwbfuse::fusion {
namespace {

namespace ml = multilateration;

constexpr int kMaxHypotheses = 16;
// NIS contribution cap in the heading-hypothesis score: one outlier must not decide the heading.
constexpr double kScoreNisCap = 30.0;

bool finite(const Vec3& v) { return v.allFinite(); }

// Latches once the horizontal position sigma is small enough, or has stopped shrinking (a
// moving target's steady state may sit above the threshold).
struct ConvergenceLatch {
  bool done = false;
  double last = std::numeric_limits<double>::infinity();
  int updates = 0;
  void reset() { *this = ConvergenceLatch{}; }
  bool check(const Mat3& cov, double threshold) {
    const double s = std::sqrt(cov(0, 0) + cov(1, 1));
    ++updates;
    if (s < threshold || (updates > 5 && s >= last)) done = true;
    last = s;
    return done;
  }
};

}  // namespace

struct TagEngine::Impl {
  TagConfig cfg;
  ekf::ImuEkfConfig ekf_cfg;  // cfg.ekf with the engine-level switches applied
  std::vector<Vec3> anchors;  // fixed at construction
  ml::SolverConfig solver;
  bool two_d = true;
  EngineCounters counters;

  // Range-only mode. `cv` (loose, on the UWB-only fixes) seeds the IMU bank and is the output
  // without an IMU when tight_coupling is off; `ro` (tight, one range at a time) is the output
  // without an IMU otherwise. `cycle` regroups ranges that arrive one anchor at a time.
  ekf::ConstantVelocityFilter cv;
  ConvergenceLatch cv_latch;
  rangeonly::RangeOnlyFilter ro;
  ConvergenceLatch ro_latch;
  rangeonly::AnchorPlane anchor_plane;
  rangeonly::RangeCycle cycle;
  int min_ranges = 3;  // the solver's minimum: 3 in 2D, 4 in 3D

  std::array<ekf::ImuEkf, kMaxHypotheses> bank;
  std::array<double, kMaxHypotheses> score{};
  int n_hyp = 1;     // configured bank size
  int n_active = 1;  // filters still running: n_hyp until the heading is resolved, then 1
  int best = 0;
  int resolved_epochs = 0;
  bool ekf_init = false;
  ConvergenceLatch ekf_latch;

  ekf::StaticDetector detector;
  bool have_imu = false;
  ImuSample last_imu;
  long imu_count = 0;
  bool have_align = false;
  double align_t = 0.0;
  Vec3 align_acc = Vec3::Zero(), align_gyro = Vec3::Zero();

  bool have_epoch = false;
  double last_epoch_t = 0.0;

  // Offline smoothing hook (fusion/smoother/node_sink.h); null in the live server. A chain of
  // nodes continues while the same filter (same bank initialisation, same slot, no recovery
  // reset) stays the output.
  smoother::NodeSink* node_sink = nullptr;
  std::array<ekf::State, kMaxHypotheses> smoother_predicted{};  // each filter before the updates
  long bank_generation = 0;
  struct ImuChain {
    long generation = -1;
    int filter = -1;
    int resets = -1;
  } imu_chain;
  int cv_chain_resets = -1;  // resets() of the range-only filter at its last node; -1: none yet
  // The tight range-only filter's state after this epoch's predict (before its ranges), and its
  // chain_breaks() at its last node (-1: none yet).
  rangeonly::RangeOnlyFilter::VecN ro_predicted = rangeonly::RangeOnlyFilter::VecN::Zero();
  rangeonly::RangeOnlyFilter::MatN ro_P_predicted = rangeonly::RangeOnlyFilter::MatN::Identity();
  rangeonly::RangeOnlyFilter::MatN ro_transition = rangeonly::RangeOnlyFilter::MatN::Identity();
  int ro_chain_breaks = -1;

  Impl(std::span<const Vec3> a, const TagConfig& c)
      : cfg(c), anchors(a.begin(), a.end()), detector(c.static_detector) {
    n_hyp = std::clamp(cfg.yaw_hypotheses, 1, kMaxHypotheses);
    double zmin = 1e300, zmax = -1e300, zsum = 0.0;
    for (const Vec3& v : anchors) {
      zmin = std::min(zmin, v.z());
      zmax = std::max(zmax, v.z());
      zsum += v.z();
    }
    const double zmean = anchors.empty() ? 0.0 : zsum / static_cast<double>(anchors.size());
    // 3D only when the anchors span height and there are enough of them; else 2D at known height.
    two_d = !std::isnan(cfg.tag_height) || anchors.size() < 4 || zmax - zmin < 0.05;
    solver.dim = two_d ? ml::Dim::Two : ml::Dim::Three;
    solver.tag_height = std::isnan(cfg.tag_height) ? zmean : cfg.tag_height;
    solver.sigma_range = cfg.range_sigma;
    ekf_cfg = cfg.ekf;
    // The loose update models the offset only for 2D fixes (the paper's geometry).
    ekf_cfg.estimate_range_offset = cfg.estimate_range_offset && (cfg.tight_coupling || two_d);
    // Without the offset state the offset is part of every range's error: the tight update must
    // not trust a range more than the solver does.
    if (!ekf_cfg.estimate_range_offset) ekf_cfg.range_sigma = std::max(ekf_cfg.range_sigma, cfg.range_sigma);
    // One bias state per anchor (the engine's anchor indices), tight coupling only: a fix mixes
    // all anchors' biases into one shift the loose model has no place for.
    ekf_cfg.anchor_biases = cfg.estimate_anchor_biases && cfg.tight_coupling
                                ? std::min(static_cast<int>(anchors.size()), kMaxAnchors)
                                : 0;
    min_ranges = two_d ? 3 : 4;
    anchor_plane = rangeonly::AnchorPlane::fit(anchors.data(), static_cast<int>(anchors.size()));
  }

  // The tight range-only filter starts from the loose one once it has accepted this many UWB
  // fixes in a row: one fix can be a mirror solution, a consistent run is not.
  static constexpr int kSeedAccepts = 3;

  void update_range_only(const RangeEpoch& e, const ml::Problem& pr) {
    // pr holds the epoch's ranges in order (gather() rejects a whole epoch, never skips one).
    if (!ro.initialised()) {
      if (!cv.initialised() || cv.consecutive_accepts() < kSeedAccepts) return;
      ro.initialise(cv.time(), cv.position(), cv.position_cov(), cfg.cv, anchor_plane);
      ro_latch.reset();
    } else if (ro.lost() && cv.consecutive_accepts() >= kSeedAccepts) {
      ro.reseed(cv.time(), cv.position(), cv.position_cov());
    }
    ro.predict(e.t);
    if (node_sink) {
      ro_predicted = ro.state_vector();
      ro_P_predicted = ro.covariance();
      ro_transition = ro.last_transition();
    }
    for (int i = 0; i < pr.n; ++i) ro.update_range(pr.anchor[i], e.ranges[i].anchor, pr.d[i], cfg.cv.range_sigma);
    if (two_d) ro.update_height(solver.tag_height);
  }

  Fix make_fix(double t, FixSource src, const Vec3& p, const Mat3& cov, const Vec3& v) const {
    Fix f;
    f.t = t;
    f.source = src;
    f.p = p;
    f.cov = cov;
    f.v = v;
    return f;
  }

  // How a common range offset shifts this epoch's UWB fix (zero when the offset is not
  // estimated, so every fix-facing call reduces to the 15-state filter's).
  Vec3 offset_gain(const ml::Problem& pr, const Vec3& p) const {
    if (!ekf_cfg.estimate_range_offset) return Vec3::Zero();
    return ekf::fix_offset_sensitivity(std::span<const Vec3>(pr.anchor.data(), pr.n), p, two_d);
  }

  // Whether the epoch's ranges, less the offset c, agree with the position their fix implies
  // (fix - g c): chi-square of the residuals with n - dim degrees of freedom against the range
  // gate's 99.9 % quantile. Without a redundant range there is nothing to test (true).
  bool ranges_agree(const ml::Problem& pr, const Vec3& fix, const Vec3& g, double c) const {
    const int dof = pr.n - (two_d ? 2 : 3);
    if (dof < 1) return true;
    const Vec3 p = fix - g * c;
    double chi2 = 0.0;
    for (int i = 0; i < pr.n; ++i) {
      const double r = (pr.d[i] - c - (p - pr.anchor[i]).norm()) / ekf_cfg.range_sigma;
      chi2 += r * r;
    }
    return chi2 <= ekf::chi2_999(dof);
  }

  void init_bank(const ml::Problem& pr) {
    // The range-only filter's position is made of offset ranges too: it sits g c off the truth.
    const Vec3 g = offset_gain(pr, cv.position());
    for (int k = 0; k < n_hyp; ++k) {
      const double yaw = 2.0 * std::numbers::pi * k / n_hyp;
      const ekf::Quat q = ekf::attitude_from_gravity(align_acc, yaw);
      bank[k].initialise(last_imu.t, cv.position(), cv.position_cov(), q, align_gyro, ekf_cfg, g);
      bank[k].add_imu(last_imu);
      score[k] = 0.0;
    }
    best = 0;
    n_active = n_hyp;
    resolved_epochs = 0;
    ++bank_generation;
    ekf_init = true;
    ekf_latch.reset();
  }

  void update_bank(const RangeEpoch& e, const ml::Problem& pr, const ml::Solution& sol) {
    const Vec3 g = sol.ok() ? offset_gain(pr, sol.p) : Vec3::Zero();
    for (int k = 0; k < n_active; ++k) {
      ekf::ImuEkf& f = bank[k];
      f.propagate_to(e.t);
      if (node_sink) smoother_predicted[k] = f.state();
      if (cfg.tight_coupling) {
        const double nis_before = sol.ok() ? f.fix_nis(sol.p, sol.cov, g) : 0.0;
        int gated = 0;
        for (int i = 0; i < pr.n; ++i) {
          const ekf::UpdateResult r = f.update_range(pr.anchor[i], e.ranges[i].anchor, pr.d[i], ekf_cfg.range_sigma);
          score[k] += std::min(r.nis, kScoreNisCap) + r.log_det_s;
          if (!r.accepted) ++gated;
        }
        const bool outvoted = gated == 1 && pr.n - 1 >= (two_d ? 2 : 3);
        // Per-range gating can settle on a wrong intersection of the circles it still accepts
        // (e.g. after the tag was carried away); the epoch's UWB fix must agree as a whole. A fix
        // whose own ranges disagree (one NLOS range) says nothing about that and must never
        // become the reset target: such an epoch is left out of the count.
        if (sol.ok() && ranges_agree(pr, sol.p, g, f.state().x.c))
          f.count_epoch(nis_before <= ekf_cfg.position_gate, outvoted, sol.p, sol.cov, g);
      } else if (sol.ok()) {
        // With the offset a state, what is left in the fix is the ranges' white noise: its
        // covariance scales from the solver's sigma (total range error) to the filter's.
        ekf::UpdateResult r;
        if (!two_d) {
          r = f.update_position_3d(sol.p, sol.cov);
        } else if (ekf_cfg.estimate_range_offset) {
          const double w = ekf_cfg.range_sigma / cfg.range_sigma;
          const ekf::FixModel model = ekf::predict_fix_xy(
              std::span<const Vec3>(pr.anchor.data(), pr.n), f.antenna_position(), f.state().x.c);
          r = f.update_fix_xy(sol.p, sol.cov * (w * w), model);
        } else {
          r = f.update_position_xy(sol.p, sol.cov);
        }
        score[k] += std::min(r.nis, kScoreNisCap) + r.log_det_s;
      }
      if (two_d) f.update_height(solver.tag_height);
    }
    const int prev_best = best;
    best = static_cast<int>(std::min_element(score.begin(), score.begin() + n_active) - score.begin());
    if (n_active > 1 && cfg.prune_hypotheses) prune_if_resolved(best == prev_best);
    counters.ekf_resets = bank[best].resets();
    counters.ranges_gated = bank[best].gated_ranges();
  }

  // The criterion is documented at TagConfig::prune_hypotheses. Pruning keeps the best
  // filter exactly as it is, so the output only changes if a pruned filter would have become the
  // best later; on the paper scenario (seeds 1..20) none did except converged duplicates.
  void prune_if_resolved(bool same_best) {
    constexpr double kDeg = std::numbers::pi / 180.0;
    const ekf::State& b = bank[best].state();
    bool resolved = std::sqrt(b.P(ekf::kTh + 2, ekf::kTh + 2)) < cfg.prune_max_yaw_sigma_deg * kDeg;
    for (int k = 0; resolved && k < n_active; ++k)
      resolved = k == best || score[k] - score[best] >= cfg.prune_score_margin ||
                 bank[k].state().x.q.angularDistance(b.x.q) < cfg.prune_duplicate_deg * kDeg;
    resolved_epochs = resolved ? (same_best ? resolved_epochs + 1 : 1) : 0;
    if (resolved_epochs < cfg.prune_epochs) return;
    if (best != 0) {
      bank[0] = bank[best];
      score[0] = score[best];
      smoother_predicted[0] = smoother_predicted[best];
      if (imu_chain.filter == best) imu_chain.filter = 0;  // the same filter, moved
    }
    best = 0;
    n_active = 1;
  }

  // One node of the output IMU filter: `pred` is its state before the updates at t.
  void record_imu_node(double t, const ekf::State& pred, bool emits_fix) {
    ekf::ImuEkf& f = bank[best];
    smoother::ImuNode n;
    n.t = t;
    n.continues = imu_chain.generation == bank_generation && imu_chain.filter == best &&
                  imu_chain.resets == f.resets();
    n.predicted = pred.x;
    n.P_predicted = pred.P;
    n.transition = f.transition_since_mark();
    n.filtered = f.state().x;
    n.P_filtered = f.state().P;
    imu_chain = {bank_generation, best, f.resets()};
    f.mark_transition();
    node_sink->imu_node(n, emits_fix);
  }

  // The nodes of one range epoch: the IMU filter's (if it was updated) and the range-only ones'.
  void record_epoch_nodes(double t, bool imu_updated, bool imu_fix, bool cv_was_initialised, bool cv_fix,
                          bool ro_was_initialised, bool ro_fix) {
    if (ro.initialised()) {
      smoother::TightRangeOnlyNode n;
      n.t = t;
      n.continues = ro_was_initialised && ro_chain_breaks == ro.chain_breaks();
      n.predicted = ro_predicted;
      n.P_predicted = ro_P_predicted;
      n.transition = ro_transition;
      n.filtered = ro.state_vector();
      n.P_filtered = ro.covariance();
      ro_chain_breaks = ro.chain_breaks();
      node_sink->tight_range_only_node(n, ro_fix);
    }
    if (imu_updated) {
      record_imu_node(t, smoother_predicted[best], imu_fix);
      // Only the output filter's transition is ever used: a chain ends when another filter
      // becomes the output. So only it composes F (and starts again from identity here).
      for (int k = 0; k < n_active; ++k) bank[k].track_transition(k == best);
    }
    if (!cv.initialised()) return;
    smoother::RangeOnlyNode n;
    n.t = t;
    n.continues = cv_was_initialised && cv_chain_resets == cv.resets();
    n.predicted = cv.predicted_state_vector();
    n.P_predicted = cv.predicted_covariance();
    n.transition = cv.last_transition();
    n.filtered = cv.state_vector();
    n.P_filtered = cv.covariance();
    cv_chain_resets = cv.resets();
    node_sink->range_only_node(n, cv_fix);
  }
};

TagEngine::TagEngine(std::span<const Vec3> anchors, const TagConfig& config)
    : impl_(std::make_unique<Impl>(anchors, config)) {}
TagEngine::~TagEngine() = default;
TagEngine::TagEngine(TagEngine&&) noexcept = default;
TagEngine& TagEngine::operator=(TagEngine&&) noexcept = default;

const EngineCounters& TagEngine::counters() const { return impl_->counters; }

void TagEngine::set_node_sink(smoother::NodeSink* sink) {
  impl_->node_sink = sink;
  if (sink) sink->set_lever_arm(impl_->ekf_cfg.lever_arm);
  for (ekf::ImuEkf& f : impl_->bank) f.track_transition(sink != nullptr);
}

RangeOffsetEstimate TagEngine::range_offset() const {
  const Impl& m = *impl_;
  RangeOffsetEstimate r;
  if (!m.ekf_init || !m.ekf_cfg.estimate_range_offset) return r;
  const ekf::State& s = m.bank[m.best].state();
  r.estimated = true;
  r.c = s.x.c;
  r.sigma = std::sqrt(s.P(ekf::kC, ekf::kC));
  return r;
}

AnchorBiasEstimate TagEngine::anchor_biases() const {
  const Impl& m = *impl_;
  AnchorBiasEstimate r;
  if (!m.ekf_init) return r;
  const ekf::AnchorBiases& ab = m.bank[m.best].anchor_biases();
  r.n = ab.n;
  for (int k = 0; k < ab.n; ++k) {
    r.b[k] = ab.b(k);
    r.sigma[k] = std::sqrt(ab.P(k, k));
  }
  return r;
}

FixBatch TagEngine::add_imu(const ImuSample& s) {
  Impl& m = *impl_;
  FixBatch out;
  if (!std::isfinite(s.t) || !finite(s.acc) || !finite(s.gyro) ||
      (m.have_imu && s.t < m.last_imu.t)) {
    ++m.counters.bad_imu;
    return out;
  }
  if (m.have_imu && s.t - m.last_imu.t > m.cfg.imu_timeout) {
    // The IMU went away and came back: the filter's inertial state is stale; start over.
    m.ekf_init = false;
    m.detector.clear();
    m.have_align = false;
  }
  m.detector.push(s.acc, s.gyro);
  m.last_imu = s;
  m.have_imu = true;
  ++m.imu_count;
  const bool is_static = m.detector.is_static();
  if (is_static) {
    m.have_align = true;
    m.align_t = s.t;
    m.align_acc = m.detector.mean_acc();
    m.align_gyro = m.detector.mean_gyro();
  }
  if (!m.cfg.use_imu || !m.ekf_init) return out;
  const bool zupt_now = m.cfg.zupt_every <= 1 || m.imu_count % m.cfg.zupt_every == 0;
  const bool quiet = m.cfg.zupt && zupt_now && m.detector.accel_quiet();
  const Vec3 mean_gyro = quiet ? m.detector.mean_gyro() : Vec3::Zero();
  const Vec3 mean_acc = quiet ? m.detector.mean_acc() : Vec3::Zero();
  for (int k = 0; k < m.n_active; ++k) {
    ekf::ImuEkf& f = m.bank[k];
    f.add_imu(s);
    // A constant-velocity drive is also quiet to an IMU: above zupt_max_speed the filter must
    // find v = 0 statistically plausible (NIS gate) before it is told so.
    // A quiet IMU can still be accelerating steadily: the filter's own attitude and bias turn the
    // mean specific force into a world acceleration, which must be near zero too.
    if (!quiet) continue;
    const ekf::Nominal& x = f.state().x;
    const Vec3 a_world = x.q * (mean_acc - x.ba) - Vec3(0.0, 0.0, m.cfg.ekf.gravity);
    if (a_world.norm() < m.cfg.zupt_max_accel) {
      const bool gated = f.state().x.v.norm() >= m.cfg.zupt_max_speed;
      const bool record = m.node_sink && k == m.best;  // a static update is a smoother node too
      if (record) m.smoother_predicted[k] = f.state();
      const bool accepted = f.update_static(mean_gyro, is_static, gated).accepted;
      if (accepted && k == m.best) ++m.counters.zupts;
      if (accepted && record) m.record_imu_node(s.t, m.smoother_predicted[k], false);
    }
  }
  return out;
}

FixBatch TagEngine::add_ranges(const RangeEpoch& e) {
  Impl& m = *impl_;
  FixBatch out;
  ml::Problem pr;
  if (!std::isfinite(e.t) || (m.have_epoch && e.t < m.last_epoch_t) ||
      ml::gather(m.anchors, e, pr) != ml::Status::Ok) {
    ++m.counters.bad_epochs;
    return out;
  }
  m.have_epoch = true;
  m.last_epoch_t = e.t;

  const ml::Solution epoch_sol = ml::solve(pr, m.solver);
  // A tag that reports its anchors one at a time gives epochs too small to solve: the UWB-only
  // fix then comes from the ranging cycle they form (at the time of its last range).
  ml::Solution sol = epoch_sol;
  double sol_t = e.t;
  bool solved = true;
  if (pr.n < m.min_ranges) {
    ml::Problem group;
    solved = m.cycle.add(e, m.anchors, group, sol_t);
    if (solved) sol = ml::solve(group, m.solver);
  }
  if (sol.ok()) {
    if (m.two_d) sol.cov(2, 2) = m.cfg.ekf.height_sigma * m.cfg.ekf.height_sigma;
    out.push(m.make_fix(sol_t, FixSource::Uwb, sol.p, sol.cov, Vec3::Zero()));
  } else if (solved) {
    ++m.counters.uwb_failures;
  }

  // Range-only filter: always kept current; it is the fused output without an IMU and the
  // position the IMU filter starts from.
  const bool cv_was_initialised = m.cv.initialised();
  if (sol.ok()) {
    if (!m.cv.initialised()) {
      m.cv.initialise(sol_t, sol.p, sol.cov, m.cfg.cv);
    } else {
      m.cv.predict(sol_t);
      m.cv.update_position_xy(sol.p, sol.cov);
    }
    if (m.two_d) m.cv.update_height(m.solver.tag_height);
  } else if (m.cv.initialised()) {
    m.cv.predict(e.t);
  }
  const bool tight_range_only = m.cfg.tight_coupling;
  const bool ro_was_initialised = m.ro.initialised();
  if (tight_range_only) m.update_range_only(e, pr);

  const bool imu_active = m.cfg.use_imu && m.have_imu && e.t - m.last_imu.t <= m.cfg.imu_timeout;
  if (imu_active && !m.ekf_init && m.cv.initialised() && m.have_align &&
      m.last_imu.t - m.align_t < 1.0)
    m.init_bank(pr);

  bool imu_updated = false, imu_fix = false, cv_fix = false, ro_fix = false;  // for the smoother hook
  if (imu_active && m.ekf_init) {
    m.update_bank(e, pr, epoch_sol);
    imu_updated = true;
    // The fix is the antenna's (the point the UWB-only fixes and the reference points are of);
    // its velocity the IMU's.
    const ekf::ImuEkf& f = m.bank[m.best];
    const Mat3 cov = f.antenna_covariance();
    if ((imu_fix = m.ekf_latch.check(cov, m.cfg.output_sigma)))
      out.push(m.make_fix(e.t, FixSource::Fused, f.antenna_position(), cov, f.state().x.v));
  } else if (tight_range_only && m.ro.initialised()) {
    if ((ro_fix = m.ro_latch.check(m.ro.position_cov(), m.cfg.output_sigma)))
      out.push(m.make_fix(e.t, FixSource::Fused, m.ro.position(), m.ro.position_cov(), m.ro.velocity()));
  } else if (m.cv.initialised()) {
    if ((cv_fix = m.cv_latch.check(m.cv.position_cov(), m.cfg.output_sigma)))
      out.push(m.make_fix(e.t, FixSource::Fused, m.cv.position(), m.cv.position_cov(), m.cv.velocity()));
  }
  if (m.node_sink) m.record_epoch_nodes(e.t, imu_updated, imu_fix, cv_was_initialised, cv_fix, ro_was_initialised, ro_fix);
  return out;
}

}  // namespace uwbfuse::fusion
