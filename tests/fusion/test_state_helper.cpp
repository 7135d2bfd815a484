// StateHelper (fusion/state/state_helper.h), the one writer of the filter's covariance: its
// measurement updates against a textbook dense Kalman update written here, inject/difference as
// inverses, and the covariance surgery (reopen, inflate, reflect, activate_slot, initialise)
// against the explicit matrices their comments describe.
#include <catch2/catch.hpp>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "fusion/sim/random.h"
#include "fusion/state/state_helper.h"
#include "random_state.h"

using namespace uwbfuse::fusion;
using namespace uwbfuse::fusion::state;
using uwbfuse::fusion::testing::normal3;
using uwbfuse::fusion::testing::random_state;
using uwbfuse::fusion::testing::random_spd;

namespace {


ImuState random_imu_state(sim::Rng& r, double scale = 0.01) {
  ImuState s;
  s.x = random_state(r);
  s.P = random_spd<kDim>(r, scale);
  return s;
}

// The first-order reset of the attitude error's covariance after injecting dth (Sola 2017,
// eq. 287): G = I - [dth/2]x on the attitude block, identity elsewhere.
ErrMat reset_jacobian(const ErrVec& dx) {
  ErrMat G = ErrMat::Identity();
  G.block<3, 3>(kTh, kTh) = Mat3::Identity() - 0.5 * skew(dx.segment<3>(kTh));
  return G;
}

bool same_nominal(const Nominal& a, const Nominal& b, double tol) {
  return difference(a, b).cwiseAbs().maxCoeff() <= tol;
}

}  // namespace

TEST_CASE("inject and difference are inverses", "[state_helper][manifold]") {
  sim::Rng r(11);
  for (int trial = 0; trial < 50; ++trial) {
    const Nominal x = random_state(r);
    ErrVec dx;
    for (int i = 0; i < kDim; ++i) dx(i) = 0.5 * r.normal();  // rotations up to ~1.5 rad
    Nominal y = x;
    inject(y, dx);
    CHECK((difference(y, x) - dx).cwiseAbs().maxCoeff() < 1e-12);
    // And the other way: x (+) (y (-) x) = y.
    const Nominal z = random_state(r);
    Nominal w = x;
    inject(w, difference(z, x));
    CHECK(same_nominal(w, z, 1e-12));
    CHECK(w.q.angularDistance(z.q) < 1e-12);
  }
  // The attitude error is local (right-multiplied): R(q (+) dth) = R(q) Exp(dth).
  const Nominal x = random_state(r);
  ErrVec dx = ErrVec::Zero();
  dx.segment<3>(kTh) = Vec3(0.3, -0.2, 0.1);
  Nominal y = x;
  inject(y, dx);
  const Mat3 expected = x.q.toRotationMatrix() * Eigen::AngleAxisd(dx.segment<3>(kTh).norm(),
                                                                    dx.segment<3>(kTh).normalized()).toRotationMatrix();
  CHECK((y.q.toRotationMatrix() - expected).cwiseAbs().maxCoeff() < 1e-14);
}

TEST_CASE("update equals a textbook dense Kalman update followed by the attitude reset", "[state_helper][update]") {
  sim::Rng r(22);
  for (int trial = 0; trial < 20; ++trial) {
    ImuState s = random_imu_state(r);
    const ImuState before = s;
    Eigen::Matrix<double, 2, kDim> H;
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < kDim; ++j) H(i, j) = r.normal();
    Eigen::Matrix2d R;
    R << 0.02, 0.005, 0.005, 0.01;
    const Eigen::Vector2d res(0.1 * r.normal(), 0.1 * r.normal());

    // Textbook: S = H P H^T + R, K = P H^T S^-1, dx = K r, P+ = (I - K H) P, then the reset.
    const ErrMat& P = before.P;
    const Eigen::Matrix2d S = H * P * H.transpose() + R;
    const Eigen::Matrix<double, kDim, 2> K = P * H.transpose() * S.inverse();
    const ErrVec dx = K * res;
    const ErrMat G = reset_jacobian(dx);
    const ErrMat P_expected = G * ((ErrMat::Identity() - K * H) * P) * G.transpose();
    const double nis = res.dot(S.inverse() * res);

    const core::UpdateResult u = StateHelper::update<2>(s, res, H, R, 0.0);
    REQUIRE(u.accepted);
    CHECK(u.nis == Approx(nis).epsilon(1e-10));
    CHECK(u.log_det_s == Approx(std::log(S.determinant())).epsilon(1e-10));
    CHECK((difference(s.x, before.x) - dx).cwiseAbs().maxCoeff() < 1e-12);
    CHECK((s.P - P_expected).cwiseAbs().maxCoeff() < 1e-10 * P.cwiseAbs().maxCoeff());
    CHECK((s.P - s.P.transpose()).cwiseAbs().maxCoeff() == 0.0);
    // The posterior is still a covariance.
    CHECK(Eigen::SelfAdjointEigenSolver<ErrMat>(s.P).eigenvalues().minCoeff() > 0.0);

    // A gate below the NIS rejects the update and leaves the state untouched.
    ImuState g = before;
    const core::UpdateResult ug = StateHelper::update<2>(g, res, H, R, 0.5 * nis);
    CHECK_FALSE(ug.accepted);
    CHECK(ug.nis == Approx(nis).epsilon(1e-10));
    CHECK(g.P == before.P);
    CHECK(same_nominal(g.x, before.x, 0.0));
  }
}

TEST_CASE("update_states equals update with H = [0 I 0]", "[state_helper][update]") {
  sim::Rng r(33);
  for (int first : {kV, kBg, kB + 2}) {
    ImuState a = random_imu_state(r), b = a;
    Eigen::Matrix<double, 3, kDim> H = Eigen::Matrix<double, 3, kDim>::Zero();
    H.block<3, 3>(0, first).setIdentity();
    const Mat3 R = Mat3::Identity() * 1e-3;
    const Vec3 res = 0.05 * normal3(r);
    const core::UpdateResult ua = StateHelper::update<3>(a, res, H, R, 0.0);
    const core::UpdateResult ub = StateHelper::update_states<3>(b, res, first, R, 0.0);
    REQUIRE(ua.accepted);
    REQUIRE(ub.accepted);
    CHECK(ua.nis == Approx(ub.nis).epsilon(1e-12));
    CHECK((a.P - b.P).cwiseAbs().maxCoeff() < 1e-14);
    CHECK(same_nominal(a.x, b.x, 1e-14));
  }
}

TEST_CASE("a non-positive-definite innovation covariance is refused", "[state_helper][update]") {
  ImuState s;
  s.P.setZero();
  const ImuState before = s;
  Eigen::Matrix<double, 1, kDim> H = Eigen::Matrix<double, 1, kDim>::Zero();
  H(kP) = 1.0;
  Eigen::Matrix<double, 1, 1> res, R;
  res << 1.0;
  R << 0.0;  // S = 0
  CHECK_FALSE(StateHelper::update<1>(s, res, H, R, 0.0).accepted);
  CHECK(s.P == before.P);
  CHECK(s.x.p == before.x.p);
}

TEST_CASE("reopen sets the given sigmas and cuts every correlation of those states", "[state_helper][surgery]") {
  sim::Rng r(44);
  ImuState s = random_imu_state(r);
  const ImuState before = s;
  const double sig[3] = {0.5, 0.6, 0.7};
  StateHelper::reopen(s, kV, 3, sig);
  for (int i = 0; i < kDim; ++i)
    for (int j = 0; j < kDim; ++j) {
      const bool ri = i >= kV && i < kV + 3, rj = j >= kV && j < kV + 3;
      if (ri && rj)
        CHECK(s.P(i, j) == (i == j ? sig[i - kV] * sig[i - kV] : 0.0));
      else if (ri || rj)
        CHECK(s.P(i, j) == 0.0);
      else
        CHECK(s.P(i, j) == before.P(i, j));
    }
  CHECK(same_nominal(s.x, before.x, 0.0));  // values kept
}

TEST_CASE("inflate scales standard deviations and keeps correlations: P -> D P D", "[state_helper][surgery]") {
  sim::Rng r(55);
  ImuState s = random_imu_state(r);
  const ImuState before = s;
  const double f = 3.0;
  StateHelper::inflate(s, kP, 6, f);
  ErrMat D = ErrMat::Identity();
  D.diagonal().segment<6>(kP).setConstant(f);
  const ErrMat expected = D * before.P * D;
  CHECK((s.P - expected).cwiseAbs().maxCoeff() < 1e-15);
  // Correlation coefficients unchanged.
  for (int i = 0; i < kDim; ++i)
    for (int j = 0; j < kDim; ++j)
      CHECK(s.P(i, j) / std::sqrt(s.P(i, i) * s.P(j, j)) ==
            Approx(before.P(i, j) / std::sqrt(before.P(i, i) * before.P(j, j))).margin(1e-12));
  CHECK(same_nominal(s.x, before.x, 0.0));
}

TEST_CASE("reflect mirrors p and v through the plane and transforms P by the reflection", "[state_helper][surgery]") {
  sim::Rng r(66);
  for (int trial = 0; trial < 10; ++trial) {
    ImuState s = random_imu_state(r);
    const ImuState before = s;
    const Vec3 n = normal3(r).normalized();
    const Vec3 c = 2.0 * normal3(r);
    StateHelper::reflect(s, n, c);
    // Geometry: the mirror image is on the other side at the same distance, displaced along n.
    const double d0 = n.dot(before.x.p - c), d1 = n.dot(s.x.p - c);
    CHECK(d1 == Approx(-d0).margin(1e-12));
    CHECK(((s.x.p - before.x.p) - (-2.0 * d0) * n).norm() < 1e-12);
    // The velocity's normal component flips, the in-plane part stays.
    CHECK(n.dot(s.x.v) == Approx(-n.dot(before.x.v)).margin(1e-12));
    CHECK(((s.x.v - n * n.dot(s.x.v)) - (before.x.v - n * n.dot(before.x.v))).norm() < 1e-12);
    // Everything else is untouched.
    CHECK(s.x.q.angularDistance(before.x.q) == 0.0);
    CHECK(s.x.ba == before.x.ba);
    CHECK(s.x.c == before.x.c);
    // P -> T P T^T with T = diag(J, J, I), J = I - 2 n n^T (explicit formula).
    const Mat3 J = Mat3::Identity() - 2.0 * n * n.transpose();
    ErrMat T = ErrMat::Identity();
    T.block<3, 3>(kP, kP) = J;
    T.block<3, 3>(kV, kV) = J;
    const ErrMat expected = T * before.P * T.transpose();
    CHECK((s.P - expected).cwiseAbs().maxCoeff() < 1e-14);
    CHECK((s.P - s.P.transpose()).cwiseAbs().maxCoeff() == 0.0);
    // Reflecting twice gives back the original.
    StateHelper::reflect(s, n, c);
    CHECK((s.x.p - before.x.p).norm() < 1e-12);
    CHECK((s.P - before.P).cwiseAbs().maxCoeff() < 1e-14);
  }
}

TEST_CASE("activate_slot sets the value and an uncorrelated variance", "[state_helper][surgery]") {
  sim::Rng r(77);
  ImuState s = random_imu_state(r);
  const ImuState before = s;
  const int slot = 5, i = kB + slot;
  StateHelper::activate_slot(s, slot, 0.12, 0.03);
  CHECK(s.x.b(slot) == 0.12);
  for (int k = 0; k < kMaxAnchors; ++k)
    if (k != slot) CHECK(s.x.b(k) == before.x.b(k));
  for (int j = 0; j < kDim; ++j) {
    CHECK(s.P(i, j) == (j == i ? Approx(0.03 * 0.03) : Approx(0.0)));
    CHECK(s.P(j, i) == s.P(i, j));
  }
  ErrMat rest = s.P - before.P;
  rest.row(i).setZero();
  rest.col(i).setZero();
  CHECK(rest.cwiseAbs().maxCoeff() == 0.0);
}

TEST_CASE("initialise takes the caller's covariance, made exactly symmetric", "[state_helper][surgery]") {
  sim::Rng r(88);
  ErrMat P = random_spd<kDim>(r, 1.0);
  P(2, 7) += 1e-9;  // slightly asymmetric, as a product of rounding would be
  ImuState s;
  StateHelper::initialise(s, P);
  CHECK((s.P - s.P.transpose()).cwiseAbs().maxCoeff() == 0.0);
  CHECK(s.P(2, 7) == Approx(0.5 * (P(2, 7) + P(7, 2))).epsilon(1e-15));
  CHECK((s.P - P).cwiseAbs().maxCoeff() <= 0.5e-9 + 1e-15);
}
