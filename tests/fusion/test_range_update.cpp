// One raw range: the IMU filter's range model and its Jacobian (update/updater_range.h) against
// finite differences, the robust weights (update/robust_weight.h) against their closed forms,
// and the robust iterated update (update/range_update.h): outliers gated or down-weighted by
// exactly the Huber rule, clean ranges used in full, and the iteration converging to the
// maximum a posteriori point found here by brute force.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "fusion/sim/random.h"
#include "fusion/update/range_update.h"
#include "fusion/update/updater_range.h"
#include "random_state.h"

using namespace uwbfuse::fusion;
using namespace uwbfuse::fusion::state;
using uwbfuse::fusion::testing::normal3;
using uwbfuse::fusion::testing::random_state;
using uwbfuse::fusion::update::RangeObservation;
using uwbfuse::fusion::update::RangeUpdateOptions;
using uwbfuse::fusion::update::RobustConfig;

namespace {

using Row = Eigen::Matrix<double, 1, kDim>;

double model_h(const Nominal& x, const Vec3& lever, const RangeObservation& o, const ErrVec& dx) {
  double h;
  Row H;
  update::imu_range_model(x, lever, o, dx, h, H);
  return h;
}

// A plain position-only state for the generic update: N = 3, range to `anchor`.
struct PositionModel {
  Vec3 x0, anchor;
  void operator()(const Vec3& dx, double& h, Eigen::Matrix<double, 1, 3>& H) const {
    const Vec3 d = x0 + dx - anchor;
    h = d.norm();
    H = (d / h).transpose();
  }
};

RobustConfig no_robustness() {
  RobustConfig c;
  c.huber_k = std::numeric_limits<double>::infinity();
  c.reject_nu = std::numeric_limits<double>::infinity();
  return c;
}

}  // namespace

TEST_CASE("range model value matches its definition", "[range][model]") {
  // d = |p + R l + v D - a| + c + b_slot, D = t - t_state + td, written out by hand.
  sim::Rng r(1);
  const Nominal x = random_state(r);
  const Vec3 lever(0.12, -0.05, 0.3);
  RangeObservation o;
  o.anchor = Vec3(4, -2, 2.5);
  o.slot = 3;
  o.t = x.t + 0.004;
  const double D = o.t - x.t + x.td;
  const double expected = (x.p + x.q.toRotationMatrix() * lever + x.v * D - o.anchor).norm() + x.c + x.b(3);
  CHECK(model_h(x, lever, o, ErrVec::Zero()) == Approx(expected).epsilon(1e-14));
  o.slot = -1;  // no slot: no per-anchor bias
  CHECK(model_h(x, lever, o, ErrVec::Zero()) == Approx(expected - x.b(3)).epsilon(1e-14));
}

TEST_CASE("range Jacobian equals central finite differences (p v th td c b, lever arm)", "[range][jacobian]") {
  sim::Rng r(2);
  for (int trial = 0; trial < 20; ++trial) {
    const Nominal x = random_state(r);
    const Vec3 lever = trial % 4 == 0 ? Vec3::Zero() : Vec3(0.2 * normal3(r));
    RangeObservation o;
    o.anchor = 4.0 * normal3(r);
    o.slot = trial % 5 == 0 ? -1 : static_cast<int>(trial % kMaxAnchors);
    o.t = x.t + 0.01 * r.uniform();  // up to one IMU period after the state
    // At the prior (dx = 0) and at a corrected state (dx != 0, as inside the iteration). H is the
    // derivative of h(x, dx) with respect to dx, the attitude's taken as an error at the corrected
    // state: h((x (+) dx) (+) e_i eps) for th, h(x, dx +- e_i eps) for the rest (the motion term
    // v D is linear in dv and dtd about the prior, updater_range.h).
    for (bool corrected : {false, true}) {
      ErrVec dx = ErrVec::Zero();
      if (corrected)
        for (int i = 0; i < kDim; ++i) dx(i) = 0.05 * r.normal();
      double h;
      Row H;
      update::imu_range_model(x, lever, o, dx, h, H);
      Nominal xc = x;
      inject(xc, dx);
      // The documented model, written out: |p + R l + v D + v0 dtd - a| + c + b, D = t - t0 + td0.
      const double D0 = o.t - x.t + x.td;
      const double written = (xc.p + xc.q * lever + xc.v * D0 + x.v * dx(kTd) - o.anchor).norm() + xc.c +
                             (o.slot >= 0 ? xc.b(o.slot) : 0.0);
      CHECK(written == Approx(h).epsilon(1e-12));
      // The attitude's error composes on the right of the corrected attitude: the prior with that
      // attitude and the same additive errors.
      Nominal xq = x;
      xq.q = xc.q;
      ErrVec dxq = dx;
      dxq.segment<3>(kTh).setZero();
      Row Hfd;
      const double eps = 1e-6;
      for (int i = 0; i < kDim; ++i) {
        ErrVec e = ErrVec::Zero();
        e(i) = eps;
        Hfd(i) = (model_h(xq, lever, o, dxq + e) - model_h(xq, lever, o, dxq - e)) / (2.0 * eps);
      }
      INFO("trial " << trial << " corrected " << corrected << "\nH   " << H << "\nHfd " << Hfd);
      CHECK((H - Hfd).cwiseAbs().maxCoeff() < 1e-7);
      // The slot's and the common offset's columns are exactly one; other slots exactly zero.
      CHECK(H(kC) == 1.0);
      for (int k = 0; k < kMaxAnchors; ++k) CHECK(H(kB + k) == (k == o.slot ? 1.0 : 0.0));
    }
  }
}

TEST_CASE("first-path and Huber inflations follow their closed forms", "[range][robust]") {
  const RobustConfig c;  // k = 2, reject 4.5, LOS gap 6 dB, 4 dB per sigma, at most x5
  // Huber: weight 1 inside k, k / |nu| beyond; the inflation of the variance is 1 / weight.
  for (double nu : {0.0, 0.5, 1.0, 1.999, 2.0}) CHECK(update::huber_variance_inflation(nu * nu, c) == 1.0);
  for (double nu : {2.5, 3.0, 4.0, 10.0}) {
    const double weight = c.huber_k / nu;
    CHECK(1.0 / update::huber_variance_inflation(nu * nu, c) == Approx(weight).epsilon(1e-14));
  }
  // The Huber influence of the residual, weight x nu, is bounded by k beyond k (the point of it).
  CHECK(3.7 / update::huber_variance_inflation(3.7 * 3.7, c) == Approx(c.huber_k));
  CHECK(update::huber_variance_inflation(-1.0, c) == 1.0);  // a negative nis (rounding) is 0
  // First path: 1 + (gap - 6) / 4, clamped to [1, 5]; no diagnostic: 1.
  CHECK(update::first_path_inflation(-80.0, -84.0, c) == 1.0);   // 4 dB: line of sight
  CHECK(update::first_path_inflation(-80.0, -86.0, c) == 1.0);   // 6 dB: the threshold
  CHECK(update::first_path_inflation(-80.0, -90.0, c) == Approx(2.0));  // 10 dB
  CHECK(update::first_path_inflation(-80.0, -93.0, c) == Approx(2.75));
  CHECK(update::first_path_inflation(-80.0, -120.0, c) == 5.0);  // clamped
  CHECK(update::first_path_inflation(std::nan(""), -90.0, c) == 1.0);
  RobustConfig off = c;
  off.use_first_path = false;
  CHECK(update::first_path_inflation(-80.0, -120.0, off) == 1.0);
}

TEST_CASE("an outlier range is gated, a moderate one down-weighted by Huber, a clean one used in full",
          "[range][robust]") {
  // A position-only state 5 m from the anchor along x with sigma 0.1 m per axis; the range is
  // along x, so the linearisation is exact along it and the Kalman answers are closed forms:
  // S = P_xx + R, dx_x = P_xx / S r, P_xx+ = P_xx R / S.
  const double s_p = 0.1, sigma = 0.05;
  const RobustConfig rc;  // k = 2, reject 4.5
  RangeUpdateOptions opt;
  const double S = s_p * s_p + sigma * sigma;
  auto run = [&](double nu_wanted, Eigen::Matrix3d& P, Vec3& dx) {
    PositionModel m{Vec3(5, 0, 0), Vec3::Zero()};
    P = Eigen::Matrix3d::Identity() * s_p * s_p;
    return update::robust_range_update<3>(P, 5.0 + nu_wanted * std::sqrt(S), sigma, rc, opt, 0, m, dx);
  };
  Eigen::Matrix3d P;
  Vec3 dx;
  SECTION("outlier beyond reject_nu: not used at all") {
    const auto res = run(6.0, P, dx);
    CHECK_FALSE(res.accepted);
    CHECK(res.gated);
    CHECK(res.nu == Approx(6.0));
    CHECK(dx.isZero());
    CHECK(P == Eigen::Matrix3d::Identity() * s_p * s_p);
  }
  SECTION("|nu| = 3 (between k and reject): used with the variance inflated by |nu| / k") {
    const double nu = 3.0;
    const auto res = run(nu, P, dx);
    REQUIRE(res.accepted);
    CHECK_FALSE(res.gated);
    CHECK(res.inflation == Approx(nu / rc.huber_k));
    const double R = sigma * sigma * nu / rc.huber_k, Sx = s_p * s_p + R;
    CHECK(dx.x() == Approx(s_p * s_p / Sx * nu * std::sqrt(S)).epsilon(1e-9));
    CHECK(std::abs(dx.y()) + std::abs(dx.z()) < 1e-12);
    CHECK(P(0, 0) == Approx(s_p * s_p * R / Sx).epsilon(1e-9));
    // Less pull than a full-weight update of the same residual would have had.
    CHECK(dx.x() < s_p * s_p / S * nu * std::sqrt(S));
  }
  SECTION("|nu| = 1: full weight") {
    const auto res = run(-1.0, P, dx);
    REQUIRE(res.accepted);
    CHECK(res.inflation == 1.0);
    CHECK(res.nu == Approx(-1.0));
    CHECK(res.residual == Approx(-std::sqrt(S)));
    CHECK(res.log_det_s == Approx(std::log(S)));
    CHECK(dx.x() == Approx(-s_p * s_p / S * std::sqrt(S)).epsilon(1e-9));
    CHECK(P(0, 0) == Approx(s_p * s_p * sigma * sigma / S).epsilon(1e-9));
    CHECK(P(1, 1) == Approx(s_p * s_p).epsilon(1e-12));  // no information across the line of sight
  }
}

TEST_CASE("the iterated update converges to the MAP point of a strongly nonlinear range", "[range][iterated]") {
  // The prior is tight along x (the anchor's direction) and loose across it, and the range says
  // the tag is much farther than the prior mean: the answer lies off to the side, where a single
  // linearisation at the prior (whose Jacobian barely sees y) lands far from it. The MAP point
  // minimises J(x) = (x - x0)^T P^-1 (x - x0) + (z - |x - a|)^2 / R; it is found here by brute
  // force (grid search with zooming) in the x-y plane, z = 0 by symmetry of the problem.
  const Vec3 anchor = Vec3::Zero(), x0(2.0, 0.3, 0.0);
  const Eigen::Matrix3d P0 = Eigen::Vector3d(0.1 * 0.1, 1.0, 1.0).asDiagonal();
  const double z = 3.0, sigma = 0.02, R = sigma * sigma;
  auto J = [&](double x, double y) {
    const Vec3 p(x, y, 0.0);
    const Vec3 e = p - x0;
    const double res = z - (p - anchor).norm();
    return e.dot(P0.inverse() * e) + res * res / R;
  };
  double bx = x0.x(), by = x0.y(), step = 4.0;  // first level: +-4 m around the prior mean
  for (int level = 0; level < 40; ++level) {
    double best = J(bx, by), nx = bx, ny = by;
    for (int i = -10; i <= 10; ++i)
      for (int j = -10; j <= 10; ++j) {
        const double v = J(bx + i * step / 10, by + j * step / 10);
        if (v < best) best = v, nx = bx + i * step / 10, ny = by + j * step / 10;
      }
    bx = nx, by = ny;
    step *= 0.5;
  }
  const Vec3 map(bx, by, 0.0);
  INFO("MAP " << map.transpose() << " range " << map.norm());
  REQUIRE(std::abs(map.norm() - z) < 0.05);  // the answer honours the tight range

  const RobustConfig rc = no_robustness();
  PositionModel m{x0, anchor};
  SECTION("iterated to convergence: the MAP point") {
    RangeUpdateOptions opt;
    opt.max_iterations = 50;
    opt.iterate_above_m = 1e-10;
    Eigen::Matrix3d P = P0;
    Vec3 dx;
    REQUIRE(update::robust_range_update<3>(P, z, sigma, rc, opt, 0, m, dx).accepted);
    INFO("IEKF " << (x0 + dx).transpose());
    CHECK((x0 + dx - map).norm() < 1e-4);
    // The posterior covariance is the one linearised at the answer: the range's direction there
    // is known to about sigma.
    const Eigen::RowVector3d u = (x0 + dx - anchor).normalized().transpose();
    const Eigen::Matrix3d Pexp = P0 - P0 * u.transpose() * u * P0 / (u * P0 * u.transpose() + R);
    CHECK((P - Pexp).cwiseAbs().maxCoeff() < 1e-6);
  }
  SECTION("a single linearisation is far off (why the update iterates)") {
    RangeUpdateOptions opt;
    opt.max_iterations = 1;
    Eigen::Matrix3d P = P0;
    Vec3 dx;
    REQUIRE(update::robust_range_update<3>(P, z, sigma, rc, opt, 0, m, dx).accepted);
    CHECK((x0 + dx - map).norm() > 0.1);
  }
  SECTION("the default options get most of the way") {
    Eigen::Matrix3d P = P0;
    Vec3 dx;
    RangeUpdateOptions one;
    one.max_iterations = 1;
    Eigen::Matrix3d P1 = P0;
    Vec3 dx1;
    update::robust_range_update<3>(P1, z, sigma, rc, one, 0, m, dx1);
    REQUIRE(update::robust_range_update<3>(P, z, sigma, rc, RangeUpdateOptions{}, 0, m, dx).accepted);
    CHECK((x0 + dx - map).norm() < 0.5 * (x0 + dx1 - map).norm());
  }
}

TEST_CASE("the iterated update on the full IMU state agrees with the same problem on position alone",
          "[range][iterated]") {
  // With a prior whose only uncertainty is position (zero lever arm, state time = range time),
  // the 25-state update must reduce to the 3-state one: the other columns of H have zero
  // variance behind them.
  sim::Rng r(9);
  ImuState s;
  s.x.p = Vec3(2.0, 0.3, 0.0);
  s.x.t = 1.0;
  s.P.setZero();
  s.P.block<3, 3>(kP, kP) = Eigen::Vector3d(0.01, 1.0, 1.0).asDiagonal();
  RangeObservation o;
  o.anchor = Vec3::Zero();
  o.d = 3.0;
  o.t = 1.0;
  o.sigma = 0.02;
  const Nominal x0 = s.x;
  auto model = [&](const ErrVec& dx, double& h, Row& H) { update::imu_range_model(x0, Vec3::Zero(), o, dx, h, H); };
  const RobustConfig rc = no_robustness();
  RangeUpdateOptions opt;
  opt.max_iterations = 50;
  opt.iterate_above_m = 1e-10;
  REQUIRE(StateHelper::update_range(s, o.d, o.sigma, rc, opt, model).accepted);
  Eigen::Matrix3d P = s.P.block<3, 3>(kP, kP);
  Eigen::Matrix3d P3 = Eigen::Vector3d(0.01, 1.0, 1.0).asDiagonal();
  Vec3 dx3;
  PositionModel m{x0.p, o.anchor};
  REQUIRE(update::robust_range_update<3>(P3, o.d, o.sigma, rc, opt, 0, m, dx3).accepted);
  CHECK((s.x.p - (x0.p + dx3)).norm() < 1e-9);
  CHECK((P - P3).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(s.x.v.norm() == 0.0);
}
