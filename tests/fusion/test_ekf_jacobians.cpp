// The error-state EKF's Jacobians against finite differences of the nominal maps, and the
// building blocks (injection, gravity alignment, process noise) against closed forms.
#include <catch2/catch.hpp>

#include <cstring>

#include "fusion/ekf/gravity_alignment.h"
#include "fusion/ekf/imu_ekf.h"
#include "fusion/ekf/lever_arm.h"
#include "fusion/ekf/propagator.h"
#include "fusion/ekf/range_offset.h"
#include "fusion/ekf/update/updater_position.h"
#include "fusion/ekf/update/updater_range.h"
#include "fusion/ekf/update/updater_zero_velocity.h"
#include "fusion/multilateration/solver.h"
#include "fusion/sim/random.h"

using namespace uwbfuse::fusion;
using namespace uwbfuse::fusion::ekf;

namespace {

Vec3 rvec(sim::Rng& r, double s) { return Vec3(r.normal(), r.normal(), r.normal()) * s; }

Nominal random_state(sim::Rng& r) {
  Nominal x;
  x.p = rvec(r, 1.0);
  x.v = rvec(r, 0.3);
  x.q = quat_exp(rvec(r, 1.0));
  x.ba = rvec(r, 0.05);
  x.bg = rvec(r, 0.01);
  x.c = 0.1 * r.normal();
  return x;
}

}  // namespace

TEST_CASE("inject and difference are inverse", "[ekf]") {
  sim::Rng r(3);
  const Nominal x = random_state(r);
  ErrVec dx;
  for (int i = 0; i < kErr; ++i) dx(i) = 0.1 * r.normal();
  Nominal y = x;
  inject(y, dx);
  CHECK((difference(y, x) - dx).norm() < 1e-12);
}

TEST_CASE("transition matrix F matches finite differences of the mechanisation", "[ekf]") {
  sim::Rng r(11);
  for (int trial = 0; trial < 5; ++trial) {
    const Nominal x = random_state(r);
    const Vec3 acc = Vec3(0.3, -0.2, 9.81) + rvec(r, 0.5);
    const Vec3 gyro = rvec(r, 0.8);
    const double dt = 0.01, g = 9.80665, eps = 1e-6;
    const ErrMat F = transition_matrix(x, acc, gyro, dt);
    Nominal x1 = x;
    propagate_nominal(x1, acc, gyro, dt, g);
    ErrMat Fnum;
    for (int j = 0; j < kErr; ++j) {
      ErrVec d = ErrVec::Zero();
      d(j) = eps;
      Nominal xp = x, xm = x;
      inject(xp, d);
      inject(xm, -d);
      propagate_nominal(xp, acc, gyro, dt, g);
      propagate_nominal(xm, acc, gyro, dt, g);
      Fnum.col(j) = (difference(xp, x1) - difference(xm, x1)) / (2 * eps);
    }
    INFO("max |F - Fnum| = " << (F - Fnum).cwiseAbs().maxCoeff());
    CHECK((F - Fnum).cwiseAbs().maxCoeff() < 1e-7);
  }
}

TEST_CASE("measurement Jacobians H match finite differences", "[ekf]") {
  sim::Rng r(5);
  const Nominal x = random_state(r);
  const Vec3 anchor(1.2, 0.0, 0.3);
  const double eps = 1e-6;
  const auto Hr = range_jacobian(x, anchor);
  const auto Hp = position_xy_jacobian();
  for (int j = 0; j < kErr; ++j) {
    ErrVec d = ErrVec::Zero();
    d(j) = eps;
    Nominal xp = x, xm = x;
    inject(xp, d);
    inject(xm, -d);
    // The tight measurement model: every range reads |p - a| + c.
    const double num_r = ((xp.p - anchor).norm() + xp.c - (xm.p - anchor).norm() - xm.c) / (2 * eps);
    CHECK(Hr(0, j) == Approx(num_r).margin(1e-8));
    const Eigen::Vector2d num_p = (xp.p - xm.p).head<2>() / (2 * eps);
    CHECK(Hp(0, j) == Approx(num_p.x()).margin(1e-8));
    CHECK(Hp(1, j) == Approx(num_p.y()).margin(1e-8));
  }
  CHECK(Hr(0, kC) == 1.0);
}

TEST_CASE("with a lever arm, the range, fix and height Jacobians match finite differences", "[ekf]") {
  sim::Rng r(17);
  const Vec3 anchor(1.2, 0.0, 0.3), lever(0.15, -0.05, 0.08);
  const double eps = 1e-6;
  for (int trial = 0; trial < 5; ++trial) {
    const Nominal x = random_state(r);
    const auto Hr = range_jacobian(x, anchor, lever);
    const auto Hp = position_xy_jacobian(x, lever);
    const auto Ha = antenna_jacobian(x, lever);
    // Independent model: the antenna at p + R l, R from the quaternion as a matrix.
    auto antenna = [&](const Nominal& y) -> Vec3 { return y.p + y.q.toRotationMatrix() * lever; };
    for (int j = 0; j < kErr; ++j) {
      ErrVec d = ErrVec::Zero();
      d(j) = eps;
      Nominal xp = x, xm = x;
      inject(xp, d);
      inject(xm, -d);
      const double num_r = ((antenna(xp) - anchor).norm() + xp.c - (antenna(xm) - anchor).norm() - xm.c) / (2 * eps);
      CHECK(Hr(0, j) == Approx(num_r).margin(1e-8));
      const Vec3 num_a = (antenna(xp) - antenna(xm)) / (2 * eps);
      for (int i = 0; i < 3; ++i) CHECK(Ha(i, j) == Approx(num_a[i]).margin(1e-8));
      CHECK(Hp(0, j) == Approx(num_a.x()).margin(1e-8));
      CHECK(Hp(1, j) == Approx(num_a.y()).margin(1e-8));
    }
    // The attitude columns are not zero: the lever arm makes the range see the heading.
    CHECK(Hr.block<1, 3>(0, kTh).norm() > 1e-3);
  }
}

TEST_CASE("with a lever arm, a filter started or reset on a fix has the antenna at the fix with "
          "the fix's covariance", "[ekf]") {
  // p_imu = fix - R l - g c makes the antenna p_imu + R l = fix - g c exactly, whatever the
  // attitude error: its covariance is the fix's plus g g^T var_c (closed form), while the IMU's
  // own position is less certain (the heading's share).
  const Vec3 lever(0.2, 0.05, 0.03), g(0.6, -0.3, 0.0);
  const Vec3 fix(0.4, 0.7, 0.3);
  Mat3 fix_cov;
  fix_cov << 4e-4, 1e-4, 0, 1e-4, 9e-4, 0, 0, 0, 2.5e-5;
  ImuEkfConfig cfg;
  cfg.lever_arm = lever;
  const Quat q(Eigen::AngleAxisd(0.9, Vec3::UnitZ()) * Eigen::AngleAxisd(0.05, Vec3::UnitX()));
  ImuEkf f;
  f.initialise(0.0, fix, fix_cov, q, Vec3::Zero(), cfg, g);
  const double var_c = cfg.init_sigma_range_offset * cfg.init_sigma_range_offset;
  CHECK((f.antenna_position() - fix).norm() < 1e-12);
  CHECK((f.state().x.p - (fix - q * lever)).norm() < 1e-12);
  const Mat3 expected = fix_cov + g * g.transpose() * var_c;
  CHECK((f.antenna_covariance() - expected).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(f.state().P(kP, kP) > expected(0, 0) + 1e-4);  // heading sigma 30 deg x 0.2 m lever
  CHECK(Eigen::LLT<ErrMat>(f.state().P).info() == Eigen::Success);

  // Move the state away, then reset on a new fix: the antenna's x, y land on fix - g c.
  f.mutable_state().x.p += Vec3(0.3, -0.2, 0.0);
  f.mutable_state().x.c = 0.12;
  const Vec3 fix2(0.8, 0.2, 0.3);
  f.reset_position(fix2, fix_cov, g);
  const Vec3 ant = f.antenna_position();
  CHECK((ant.head<2>() - (fix2 - g * 0.12).head<2>()).norm() < 1e-12);
  const double var_c2 = f.state().P(kC, kC);
  const Eigen::Matrix2d expected2 = fix_cov.topLeftCorner<2, 2>() + g.head<2>() * g.head<2>().transpose() * var_c2;
  CHECK((f.antenna_covariance().topLeftCorner<2, 2>() - expected2).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(Eigen::LLT<ErrMat>(f.state().P).info() == Eigen::Success);
}

TEST_CASE("a level, still IMU reading +g keeps the state still", "[ekf]") {
  State s;
  s.P = ErrMat::Identity() * 1e-4;
  const ImuNoiseDensities n = paper_imu_noise();
  for (int i = 0; i < 1000; ++i) propagate(s, Vec3(0, 0, 9.80665), Vec3::Zero(), 0.01, 9.80665, n);
  CHECK(s.x.v.norm() < 1e-12);
  CHECK(s.x.p.norm() < 1e-12);
  CHECK(s.x.t == Approx(10.0));
  // Covariance grew and stayed symmetric positive definite.
  CHECK(s.P(kV, kV) > 1e-4);
  CHECK((s.P - s.P.transpose()).norm() == 0.0);
  CHECK(Eigen::LLT<ErrMat>(s.P).info() == Eigen::Success);
}

TEST_CASE("predicts and every kind of update keep P exactly symmetric", "[ekf]") {
  // The predict and the update's attitude reset only form one triangle of what they change and
  // mirror it; this holds them to it, with a lever arm so the attitude enters every H.
  sim::Rng r(17);
  ImuEkfConfig cfg;
  cfg.lever_arm = Vec3(0.05, -0.02, 0.1);
  ImuEkf f;
  f.initialise(0.0, Vec3(0.6, 0.6, 0.3), Mat3::Identity() * 0.01, quat_exp(Vec3(0.02, -0.01, 0.7)),
               Vec3(0.001, -0.002, 0.0005), cfg);
  const Vec3 anchors[] = {{0.0, 0.0, 0.3}, {1.2, 0.0, 0.3}, {0.0, 1.2, 0.3}, {1.2, 1.2, 2.0}};
  const Mat3 fix_cov = Mat3::Identity() * 1e-3;
  double worst = 0.0;
  int accepted = 0;
  for (int i = 1; i <= 400; ++i) {
    f.add_imu({i * 0.01, Vec3(0.1, -0.05, 9.80665) + rvec(r, 0.3), rvec(r, 0.2)});
    worst = std::max(worst, (f.state().P - f.state().P.transpose()).cwiseAbs().maxCoeff());
    const Vec3 ant = f.antenna_position();
    for (const Vec3& a : anchors) accepted += f.update_range(a, (ant - a).norm() + 0.02 * r.normal(), 0.05).accepted;
    if (i % 4 == 0) accepted += f.update_static(rvec(r, 0.01), true, false).accepted;
    if (i % 5 == 0) accepted += f.update_position_3d(ant + rvec(r, 0.02), fix_cov).accepted;
    if (i % 6 == 0) accepted += f.update_position_xy(ant + rvec(r, 0.02), fix_cov).accepted;
    if (i % 7 == 0) f.update_height(ant.z() + 0.005 * r.normal());
    worst = std::max(worst, (f.state().P - f.state().P.transpose()).cwiseAbs().maxCoeff());
  }
  CHECK(accepted > 1000);
  CHECK(worst == 0.0);
  CHECK(Eigen::LLT<ErrMat>(f.state().P).info() == Eigen::Success);
}

TEST_CASE("discrete process noise is spectral density times dt", "[ekf]") {
  Nominal x;
  x.q = quat_exp(Vec3(0.0, 0.0, 0.7));  // yaw must not matter for isotropic noise
  ImuNoiseDensities n;
  n.accel_white = Vec3::Constant(2e-3);
  n.gyro_white = Vec3(1e-4, 2e-4, 3e-4);
  n.accel_bias_rw = Vec3::Constant(1e-5);
  n.gyro_bias_rw = Vec3::Constant(1e-6);
  const double dt = 0.02;
  const ErrMat Q = process_noise(x, dt, n);
  CHECK(Q(kV, kV) == Approx(4e-6 * dt));
  CHECK(Q(kP, kP) == Approx(4e-6 * dt * dt * dt / 3));
  CHECK(Q(kP, kV) == Approx(4e-6 * dt * dt / 2));
  CHECK(Q(kTh + 2, kTh + 2) == Approx(9e-8 * dt));
  CHECK(Q(kBg, kBg) == Approx(1e-12 * dt));
  // ARW 1 deg/sqrt(h) is (pi/180)/60 rad/s/sqrt(Hz).
  CHECK(arw_to_density(1.0) == Approx(2.9088820866572e-4));
}

TEST_CASE("attitude from gravity recovers roll and pitch", "[ekf]") {
  const double roll = 0.05, pitch = -0.08, yaw = 1.0;
  const Mat3 R = (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
                  Eigen::AngleAxisd(roll, Vec3::UnitX()))
                     .toRotationMatrix();
  const Vec3 f = R.transpose() * Vec3(0, 0, 9.80665);  // what a still IMU reads
  const Quat q = attitude_from_gravity(f, yaw);
  CHECK((q.toRotationMatrix() - R).norm() < 1e-12);
  // And the mechanisation then predicts zero acceleration.
  Nominal x;
  x.q = q;
  propagate_nominal(x, f, Vec3::Zero(), 1.0, 9.80665);
  CHECK(x.v.norm() < 1e-12);
}

TEST_CASE("Joseph update with a consistent measurement shrinks the covariance; gate rejects",
          "[ekf]") {
  State s;
  s.P = ErrMat::Identity() * 0.01;
  const Eigen::Matrix2d R = Eigen::Matrix2d::Identity() * 0.01;
  const UpdateResult ok = update_position_xy(s, Eigen::Vector2d(0.1, -0.1), R, kChi2_999[2]);
  CHECK(ok.accepted);
  CHECK(ok.nis == Approx(0.02 / 0.02));
  CHECK(s.x.p.x() == Approx(0.05));
  CHECK(s.P(0, 0) == Approx(0.005));
  const Vec3 before = s.x.p;
  const UpdateResult bad = update_position_xy(s, Eigen::Vector2d(5.0, 5.0), R, kChi2_999[2]);
  CHECK_FALSE(bad.accepted);
  CHECK(s.x.p == before);
}

namespace {
// The Joseph correction forms only P's upper triangle and mirrors it: the same bits as the
// full expression P + K W^T + W K^T, for every shape the filters use.
template <int N, int M>
void check_joseph_triangle(sim::Rng& rng) {
  using PM = Eigen::Matrix<double, N, N>;
  using NM = Eigen::Matrix<double, N, M>;
  for (int trial = 0; trial < 20; ++trial) {
    PM A;
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N; ++i) A(i, j) = rng.normal();
    PM P = A * A.transpose() + PM::Identity();
    symmetrize(P);
    NM K, PHt;
    Eigen::Matrix<double, M, M> S;
    for (int j = 0; j < M; ++j) {
      for (int i = 0; i < N; ++i) K(i, j) = rng.normal(), PHt(i, j) = rng.normal();
      for (int i = 0; i < M; ++i) S(i, j) = rng.normal();
    }
    const NM W = 0.5 * (K * S) - PHt;
    PM want = P;
    want.noalias() += K.lazyProduct(W.transpose()) + W.lazyProduct(K.transpose());
    detail::add_joseph_correction(P, K, S, PHt);
    INFO("N " << N << " M " << M);
    CHECK(std::memcmp(P.data(), want.data(), sizeof(double) * N * N) == 0);
    CHECK(P == P.transpose());
  }
}
}  // namespace

TEST_CASE("Joseph correction from its upper triangle equals the full expression bit for bit", "[ekf]") {
  sim::Rng rng(11);
  check_joseph_triangle<16, 1>(rng);
  check_joseph_triangle<16, 2>(rng);
  check_joseph_triangle<16, 3>(rng);
  check_joseph_triangle<14, 1>(rng);
  check_joseph_triangle<kAug, 1>(rng);
  check_joseph_triangle<kAug, 3>(rng);
  check_joseph_triangle<6, 2>(rng);
  check_joseph_triangle<5, 1>(rng);
}

TEST_CASE("zero-velocity and zero-rate updates pick P's columns: the dense-H update's result", "[ekf]") {
  sim::Rng rng(12);
  for (int trial = 0; trial < 10; ++trial) {
    State s;
    s.x = random_state(rng);
    ErrMat A;
    for (int j = 0; j < kErr; ++j)
      for (int i = 0; i < kErr; ++i) A(i, j) = 0.1 * rng.normal();
    s.P = A * A.transpose() + 1e-4 * ErrMat::Identity();
    symmetrize(s.P);
    for (const int first : {kV, kBg}) {
      State dense = s, picked = s;
      Eigen::Matrix<double, 3, kErr> H = Eigen::Matrix<double, 3, kErr>::Zero();
      H.middleCols<3>(first).setIdentity();
      const Vec3 r = rvec(rng, 0.01);
      const Mat3 R = Mat3::Identity() * 1e-4;
      const UpdateResult a = kalman_update<3>(dense, r, H, R, 0.0);
      const UpdateResult b = kalman_update_states<3>(picked, r, first, R, 0.0);
      REQUIRE(a.accepted);
      REQUIRE(b.accepted);
      CHECK(a.nis == b.nis);
      CHECK(dense.P == picked.P);
      CHECK(dense.x.p == picked.x.p);
      CHECK(dense.x.v == picked.x.v);
      CHECK(dense.x.q.coeffs() == picked.x.q.coeffs());
      CHECK(dense.x.bg == picked.x.bg);
    }
  }
}

TEST_CASE("the fix model of offset ranges matches the UWB solver and, for small c, p + g c",
          "[ekf][offset]") {
  // The loose update's h(p, c) against an independent answer: the project's LS + Gauss-Newton
  // solver run on exact ranges |p - a| + c; and its c-derivative at c = 0 against g.
  namespace ml = multilateration;
  const std::vector<Vec3> anchors = {{0.0, 0.0, 0.3}, {1.2, 0.0, 0.3}, {0.0, 1.2, 0.3}};
  const double g_expected[9] = {1.35, 1.35, 1.12, 0.39, 1.00, 1.35, 1.12, 0.39, 0.08};  // issue 2
  const Vec3 stops[9] = {{0.9, 0.9, 0.3}, {0.6, 0.9, 0.3}, {0.3, 0.9, 0.3}, {0.3, 0.6, 0.3}, {0.6, 0.6, 0.3},
                         {0.9, 0.6, 0.3}, {0.9, 0.3, 0.3}, {0.6, 0.3, 0.3}, {0.3, 0.3, 0.3}};
  for (int k = 0; k < 9; ++k) {
    const Vec3& p = stops[k];
    for (double c : {0.0, 0.06, 0.12, 0.25}) {
      ml::Problem pr;
      for (int i = 0; i < 3; ++i) {
        pr.anchor[pr.n] = anchors[i];
        pr.d[pr.n++] = (p - anchors[i]).norm() + c;
      }
      ml::SolverConfig cfg;
      const ml::Solution sol = ml::solve(pr, cfg);
      REQUIRE(sol.ok());
      const FixModel m = predict_fix_xy(anchors, p, c);
      REQUIRE(m.ok);
      INFO("stop " << k << " c " << c);
      // The solver stops at a relative cost decrease of 1e-6, so it agrees to its precision;
      // the model's fix is a stationary point of the same cost to machine precision.
      CHECK((m.h - sol.p.head<2>()).norm() < 5e-4);
      Eigen::Vector2d grad = Eigen::Vector2d::Zero();
      for (int i = 0; i < 3; ++i) {
        const Vec3 q(m.h.x(), m.h.y(), p.z());
        const double rho = (q - anchors[i]).norm();
        grad += (q - anchors[i]).head<2>() / rho * (pr.d[i] - rho);
      }
      CHECK(grad.norm() < 1e-9);
    }
    const Vec3 g = fix_offset_sensitivity(anchors, p, true);
    const FixModel m0 = predict_fix_xy(anchors, p, 0.0);
    CHECK((m0.dc - g.head<2>()).norm() < 1e-5);
    CHECK((m0.dp - Eigen::Matrix2d::Identity()).norm() < 1e-5);  // at c = 0 the fix is p
    CHECK(g.norm() == Approx(g_expected[k]).margin(0.006));
  }
}
