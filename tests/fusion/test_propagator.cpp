// The IMU propagator (fusion/state/propagator.h): the error-state transition F against central
// finite differences of the nominal map itself, the process noise against the closed forms of
// integrated white noise (and a Monte-Carlo of sub-stepped noisy mechanisation), and the
// structured covariance step against a dense P' = F P F^T + Q formed here.
#include <catch2/catch.hpp>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "fusion/sim/random.h"
#include "fusion/state/propagator.h"
#include "random_state.h"

using namespace uwbfuse::fusion;
using namespace uwbfuse::fusion::state;
using uwbfuse::fusion::testing::normal3;
using uwbfuse::fusion::testing::random_state;
using uwbfuse::fusion::testing::random_spd;

namespace {

constexpr double kG = 9.80665;


// A specific force near gravity (a moving, tilted IMU) and a rate of a turning platform.
Vec3 random_acc(const Nominal& x, sim::Rng& r) { return x.q.conjugate() * Vec3(0, 0, kG) + 2.0 * normal3(r); }
Vec3 random_gyro(sim::Rng& r) { return 1.0 * normal3(r); }

ImuNoiseDensities random_noise(sim::Rng& r) {
  ImuNoiseDensities n;
  auto pos3 = [&](double s) { return Vec3(s * (0.5 + r.uniform()), s * (0.5 + r.uniform()), s * (0.5 + r.uniform())); };
  n.accel_white = pos3(4e-3);
  n.gyro_white = pos3(5e-4);
  n.accel_bias_rw = pos3(1e-3);
  n.gyro_bias_rw = pos3(5e-5);
  return n;
}

}  // namespace

TEST_CASE("transition matrix equals central finite differences of the nominal map", "[propagator][jacobian]") {
  sim::Rng r(101);
  // dt 0.01 (one 100 Hz sample) and 0.1 (max_dt): the larger step exercises the dt^2 terms and
  // the right Jacobian of a large rotation increment.
  for (double dt : {0.01, 0.1}) {
    for (int trial = 0; trial < 10; ++trial) {
      const Nominal x = random_state(r);
      const Vec3 acc = random_acc(x, r), gyro = random_gyro(r);
      const ErrMat F = transition_matrix(x, acc, gyro, dt);
      Nominal x1 = x;
      propagate_nominal(x1, acc, gyro, dt, kG);
      ErrMat Ffd;
      const double eps = 1e-6;
      for (int i = 0; i < kDim; ++i) {
        ErrVec d = ErrVec::Zero();
        d(i) = eps;
        Nominal xp = x, xm = x;
        inject(xp, d);
        inject(xm, -d);
        propagate_nominal(xp, acc, gyro, dt, kG);
        propagate_nominal(xm, acc, gyro, dt, kG);
        // Both ends measured from the propagated nominal in the error state's own coordinates.
        Ffd.col(i) = (difference(xp, x1) - difference(xm, x1)) / (2.0 * eps);
      }
      INFO("dt " << dt << " trial " << trial << "\nF - Ffd max " << (F - Ffd).cwiseAbs().maxCoeff());
      // Rounding: |p| ~ 10 m at eps 1e-6 leaves ~1e-9; truncation is O(eps^2) ~ 1e-12.
      CHECK((F - Ffd).cwiseAbs().maxCoeff() < 1e-6);
    }
  }
}

TEST_CASE("a level, still IMU measuring gravity stays still", "[propagator]") {
  Nominal x;
  x.p = Vec3(1, 2, 3);
  for (int k = 0; k < 1000; ++k) propagate_nominal(x, Vec3(0, 0, kG), Vec3::Zero(), 0.01, kG);
  CHECK(x.p.isApprox(Vec3(1, 2, 3), 1e-12));
  CHECK(x.v.norm() < 1e-12);
  CHECK(x.t == Approx(10.0));
  // A gyro reading equal to its bias is no rotation; a bias on the accelerometer cancels too.
  x.bg = Vec3(0.01, -0.02, 0.03);
  x.ba = Vec3(0.1, 0.0, -0.2);
  propagate_nominal(x, Vec3(0.1, 0.0, kG - 0.2), x.bg, 0.1, kG);
  CHECK(x.q.angularDistance(Quat::Identity()) < 1e-12);
  CHECK(x.v.norm() < 1e-12);
}

TEST_CASE("process noise matches the closed forms of integrated white noise and random walks", "[propagator][noise]") {
  sim::Rng r(202);
  const Nominal x = random_state(r);
  const ImuNoiseDensities n = random_noise(r);
  const ParameterWalks w{1e-4, 2e-4, 3e-4};
  const double dt = 0.05;
  const int slots = 3;
  const ErrMat Q = process_noise(x, dt, n, w, slots);
  const Mat3 R = x.q.toRotationMatrix();
  // White acceleration of density s (body frame) enters v as its integral and p as its double
  // integral: Var = S [dt^3/3 dt^2/2; dt^2/2 dt] with S = R diag(s^2) R^T in the world.
  const Mat3 S = R * n.accel_white.cwiseAbs2().asDiagonal() * R.transpose();
  CHECK((Q.block<3, 3>(kP, kP) - S * dt * dt * dt / 3.0).norm() < 1e-15);
  CHECK((Q.block<3, 3>(kP, kV) - S * dt * dt / 2.0).norm() < 1e-15);
  CHECK((Q.block<3, 3>(kV, kV) - S * dt).norm() < 1e-15);
  // The angle is the integral of white rate noise: a random walk, N^2 dt per axis.
  for (int i = 0; i < 3; ++i) {
    CHECK(Q(kTh + i, kTh + i) == Approx(n.gyro_white(i) * n.gyro_white(i) * dt).epsilon(1e-12));
    CHECK(Q(kBa + i, kBa + i) == Approx(n.accel_bias_rw(i) * n.accel_bias_rw(i) * dt).epsilon(1e-12));
    CHECK(Q(kBg + i, kBg + i) == Approx(n.gyro_bias_rw(i) * n.gyro_bias_rw(i) * dt).epsilon(1e-12));
  }
  CHECK(Q(kTd, kTd) == Approx(1e-8 * dt).epsilon(1e-12));
  CHECK(Q(kC, kC) == Approx(4e-8 * dt).epsilon(1e-12));
  // Only the active bias slots walk; inactive ones stay exactly zero (uncorrelated, unused).
  for (int k = 0; k < kMaxAnchors; ++k) CHECK(Q(kB + k, kB + k) == (k < slots ? Approx(9e-8 * dt) : Approx(0.0)));
  // Nothing else: no cross terms between different noise sources.
  ErrMat rest = Q;
  rest.block<6, 6>(kP, kP).setZero();
  rest.diagonal().setZero();
  CHECK(rest.cwiseAbs().maxCoeff() == 0.0);
  // Summed over steps the random walks do not depend on the step (a property of the densities).
  const ErrMat Q10 = process_noise(x, dt / 10.0, n, w, slots);
  CHECK((10.0 * Q10.block<3, 3>(kV, kV) - Q.block<3, 3>(kV, kV)).norm() < 1e-15);
  CHECK(10.0 * Q10(kTh, kTh) == Approx(Q(kTh, kTh)).epsilon(1e-12));
  // Symmetric positive semi-definite.
  CHECK((Q - Q.transpose()).cwiseAbs().maxCoeff() < 1e-18);
  const Eigen::SelfAdjointEigenSolver<ErrMat> es(Q);
  CHECK(es.eigenvalues().minCoeff() > -1e-20);
}

TEST_CASE("process noise with equal accelerometer axes is the rotated closed form, exactly symmetric",
          "[propagator][noise]") {
  // The usual configuration (one density for all three axes) takes its own path in the
  // propagator: R diag(s^2) R^T = s^2 I. Same closed form as above, and a covariance step that
  // leaves a symmetric P exactly symmetric.
  sim::Rng r(203);
  const Nominal x = random_state(r);
  ImuNoiseDensities n = random_noise(r);
  n.accel_white.setConstant(3.9e-3);
  const double dt = 0.05;
  const ErrMat Q = process_noise(x, dt, n, ParameterWalks{}, 2);
  const Mat3 R = x.q.toRotationMatrix();
  const Mat3 S = R * n.accel_white.cwiseAbs2().asDiagonal() * R.transpose();
  CHECK((Q.block<3, 3>(kP, kP) - S * dt * dt * dt / 3.0).norm() < 1e-15);
  CHECK((Q.block<3, 3>(kP, kV) - S * dt * dt / 2.0).norm() < 1e-15);
  CHECK((Q.block<3, 3>(kV, kV) - S * dt).norm() < 1e-15);
  for (const Vec3& d : {Vec3(3.9e-3, 3.9e-3, 3.9e-3), Vec3(3e-3, 4e-3, 5e-3)}) {
    n.accel_white = d;
    const Eigen::Matrix<double, kDim, kDim> A = Eigen::Matrix<double, kDim, kDim>::NullaryExpr(
        [&r](Eigen::Index, Eigen::Index) { return r.uniform() - 0.5; });
    ErrMat P = A * A.transpose() * 1e-2;
    P.bottomRightCorner<kMaxAnchors - 2, kMaxAnchors - 2>().setZero();
    P.block<kDim, kMaxAnchors - 2>(0, kB + 2).setZero();
    P.block<kMaxAnchors - 2, kDim>(kB + 2, 0).setZero();
    for (int k = 0; k < 20; ++k) propagate_covariance(P, x, random_acc(x, r), random_gyro(r), 0.01, n, ParameterWalks{}, 2);
    CHECK((P - P.transpose()).cwiseAbs().maxCoeff() == 0.0);
  }
}

TEST_CASE("process noise of p, v and th agrees with a Monte-Carlo of sub-stepped noisy mechanisation",
          "[propagator][noise][montecarlo]") {
  // The same interval dt mechanised in 50 sub-steps with white noise of the densities drawn
  // per sub-step (sigma = density / sqrt(h)): the error of the noisy run against the clean one,
  // over many runs, has the covariance the continuous densities integrate to. One source at a
  // time (accelerometer only, then gyroscope only), so the cross-coupling of the tilt into v,
  // which Q leaves to F, does not enter.
  sim::Rng r(303);
  Nominal x0 = random_state(r);
  x0.ba.setZero();
  x0.bg.setZero();
  // No rotation over the step: Q holds R at the step's start (the mechanisation's own
  // convention), and a turning IMU would carry anisotropic body-frame noise into other world axes
  // by the step's rotation, which is F's business, not Q's.
  const Vec3 acc = random_acc(x0, r), gyro = Vec3::Zero();
  const double dt = 0.1;
  const int sub = 50;
  const double h = dt / sub;
  ImuNoiseDensities n = random_noise(r);
  n.accel_white *= 100.0;  // large, so the statistics are not lost in rounding
  n.gyro_white *= 100.0;
  const ErrMat Q = process_noise(x0, dt, n, ParameterWalks{}, 0);
  Nominal clean = x0;
  for (int k = 0; k < sub; ++k) propagate_nominal(clean, acc, gyro, h, kG);

  constexpr int kRuns = 20000;
  // Relative standard error of a variance from kRuns samples: sqrt(2 / kRuns) = 1 %; 5 % is 5 sigma.
  const double tol = 0.05;
  SECTION("accelerometer white noise -> p and v") {
    Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();
    for (int run = 0; run < kRuns; ++run) {
      Nominal y = x0;
      for (int k = 0; k < sub; ++k)
        propagate_nominal(y, acc + n.accel_white.cwiseProduct(normal3(r)) / std::sqrt(h), gyro, h, kG);
      const Eigen::Matrix<double, 6, 1> e = difference(y, clean).head<6>();
      C += e * e.transpose();
    }
    C /= kRuns;
    const Eigen::Matrix<double, 6, 6> Qpv = Q.block<6, 6>(kP, kP);
    INFO("MC\n" << C << "\nQ\n" << Qpv);
    // Compared relative to the diagonal scales (correlation-normalised), so the off-diagonal
    // entries are held to the same statistical tolerance.
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) {
        const double s = std::sqrt(Qpv(i, i) * Qpv(j, j));
        CHECK(std::abs(C(i, j) - Qpv(i, j)) < tol * s);
      }
  }
  SECTION("gyroscope white noise -> th") {
    Mat3 C = Mat3::Zero();
    for (int run = 0; run < kRuns; ++run) {
      Nominal y = x0;
      for (int k = 0; k < sub; ++k)
        propagate_nominal(y, acc, gyro + n.gyro_white.cwiseProduct(normal3(r)) / std::sqrt(h), h, kG);
      const Vec3 e = difference(y, clean).segment<3>(kTh);
      C += e * e.transpose();
    }
    C /= kRuns;
    const Mat3 Qth = Q.block<3, 3>(kTh, kTh);
    INFO("MC\n" << C << "\nQ\n" << Qth);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const double s = std::sqrt(Qth(i, i) * Qth(j, j));
        CHECK(std::abs(C(i, j) - Qth(i, j)) < tol * s);
      }
  }
}

TEST_CASE("structured covariance step equals the dense F P F^T + Q", "[propagator][covariance]") {
  sim::Rng r(404);
  for (int trial = 0; trial < 20; ++trial) {
    const Nominal x = random_state(r);
    const Vec3 acc = random_acc(x, r), gyro = random_gyro(r);
    const double dt = trial % 2 == 0 ? 0.01 : 0.1;
    const ImuNoiseDensities n = random_noise(r);
    const ParameterWalks w{1e-3, 2e-3, 3e-3};
    const int slots = trial % (kMaxAnchors + 1);
    ErrMat P = random_spd<kDim>(r, 0.1);
    // Inactive slots carry zero variance and no correlation, as the filter keeps them.
    for (int k = slots; k < kMaxAnchors; ++k) {
      P.row(kB + k).setZero();
      P.col(kB + k).setZero();
    }
    const ErrMat F = transition_matrix(x, acc, gyro, dt);
    const ErrMat Q = process_noise(x, dt, n, w, slots);
    const ErrMat dense = F * P * F.transpose() + Q;
    ErrMat structured = P;
    propagate_covariance(structured, x, acc, gyro, dt, n, w, slots);
    INFO("trial " << trial << " max |diff| " << (structured - dense).cwiseAbs().maxCoeff());
    CHECK((structured - dense).cwiseAbs().maxCoeff() < 1e-12 * dense.cwiseAbs().maxCoeff());
    // Exactly symmetric (the updates rely on it).
    CHECK((structured - structured.transpose()).cwiseAbs().maxCoeff() == 0.0);
    for (int k = slots; k < kMaxAnchors; ++k) CHECK(structured.row(kB + k).cwiseAbs().maxCoeff() == 0.0);
  }
}

TEST_CASE("transition matrices compose: one dense step per sample equals repeated structured steps",
          "[propagator][covariance]") {
  // Along a propagated trajectory (the state at each step's start is the nominal there), the
  // structured steps must stay equal to the dense recursion: no drift of the block bookkeeping.
  sim::Rng r(505);
  Nominal x = random_state(r);
  const ImuNoiseDensities n = random_noise(r);
  const ParameterWalks w{1e-4, 1e-4, 1e-4};
  ErrMat P = random_spd<kDim>(r, 0.01), Pd = P;
  for (int k = 0; k < 200; ++k) {
    const Vec3 acc = random_acc(x, r), gyro = random_gyro(r);
    const ErrMat F = transition_matrix(x, acc, gyro, 0.01);
    Pd = F * Pd * F.transpose() + process_noise(x, 0.01, n, w, kMaxAnchors);
    propagate_covariance(P, x, acc, gyro, 0.01, n, w, kMaxAnchors);
    propagate_nominal(x, acc, gyro, 0.01, kG);
  }
  CHECK((P - Pd).cwiseAbs().maxCoeff() < 1e-10 * Pd.cwiseAbs().maxCoeff());
}
