#include "fusion/state/propagator.h"

#include <algorithm>

namespace uwbfuse::fusion::state {
namespace {

// The non-identity blocks of F (rows p v th; columns v th ba bg). Every other row of F is a unit
// row, so F P F^T is formed block by block on the rows and columns F changes only.
struct TransitionBlocks {
  double dt;
  Mat3 p_th, p_ba;    // dp' / dth, dp' / dba
  Mat3 v_th, v_ba;    // dv' / dth, dv' / dba
  Mat3 th_th, th_bg;  // dth' / dth, dth' / dbg
};

// Jr(wdt) from the half-angle terms dq = Exp(wdt) already holds (cos(a/2) = dq.w,
// sin(a/2) = |dq.vec|): 1 - cos a = 2 sin^2(a/2), sin a = 2 sin(a/2) cos(a/2), so the step needs
// no second sine and cosine.
Mat3 step_right_jacobian(const StepAttitude& att) {
  const double a = att.wdt.norm();
  if (a < 1e-6) return Mat3::Identity() - 0.5 * skew(att.wdt);
  const double s = att.dq.vec().norm(), c = std::abs(att.dq.w());
  const Mat3 K = skew(att.wdt);
  return Mat3::Identity() - (2.0 * s * s) / (a * a) * K + (a - 2.0 * s * c) / (a * a * a) * K * K;
}

TransitionBlocks transition_blocks(const Nominal& x, const StepAttitude& a, const Vec3& acc, double dt) {
  const Mat3& R = a.R;
  const Vec3 f = acc - x.ba;
  TransitionBlocks b;
  b.dt = dt;
  const Mat3 Rf = R * skew(f);
  b.v_th = -Rf * dt;
  b.v_ba = -R * dt;
  b.p_th = -0.5 * Rf * dt * dt;
  b.p_ba = -0.5 * R * dt * dt;
  b.th_th = a.dq.toRotationMatrix().transpose();
  b.th_bg = -step_right_jacobian(a) * dt;
  return b;
}

void add_process_noise(ErrMat& P, const Mat3& R, double dt, const ImuNoiseDensities& n, const ParameterWalks& w,
                       int slots) {
  // Accelerometer white noise is body-frame; it reaches p and v rotated into the world: R D R^T,
  // which for the usual equal axes is D itself. Formed exactly symmetric, so P stays so.
  const Vec3 d = n.accel_white.cwiseAbs2();
  Mat3 Sa;
  if (d.x() == d.y() && d.y() == d.z()) {
    Sa = d.x() * Mat3::Identity();
  } else {
    Sa = R * d.asDiagonal() * R.transpose();
    symmetrize<3>(Sa);
  }
  P.block<3, 3>(kP, kP) += Sa * (dt * dt * dt / 3.0);
  P.block<3, 3>(kP, kV) += Sa * (dt * dt / 2.0);
  P.block<3, 3>(kV, kP) += Sa * (dt * dt / 2.0);
  P.block<3, 3>(kV, kV) += Sa * dt;
  P.block<3, 3>(kTh, kTh).diagonal() += n.gyro_white.cwiseAbs2() * dt;
  P.block<3, 3>(kBa, kBa).diagonal() += n.accel_bias_rw.cwiseAbs2() * dt;
  P.block<3, 3>(kBg, kBg).diagonal() += n.gyro_bias_rw.cwiseAbs2() * dt;
  P(kTd, kTd) += w.td * w.td * dt;
  P(kC, kC) += w.c * w.c * dt;
  // Unused slots keep zero variance: nothing can then correlate with them.
  for (int k = 0; k < slots && k < kMaxAnchors; ++k) P(kB + k, kB + k) += w.b * w.b * dt;
}

// The rows of F that are not unit rows: p, v, th (the first kMoved error states).
constexpr int kMoved = kBa;
static_assert(kP == 0 && kV == 3 && kTh == 6 && kBa == 9, "the propagator assumes p, v, th first");

// The covariance step works on the first N = kB + active slots rows and columns: the inactive
// bias slots' are zero and stay zero (F is the identity there, Q adds nothing), and a fixed N
// per slot count keeps the products fixed-size.
template <int N>
using MovedCols = Eigen::Matrix<double, N, kMoved>;

// At = P F[moved rows]^T = (F[moved rows] P)^T (P is symmetric): each of its 9 columns is a sum of
// P's columns with F's entries as weights. p_th and p_ba are dt / 2 times v_th and v_ba, so the p
// columns reuse the v columns' sums.
template <int N>
void left_multiply(const TransitionBlocks& b, const ErrMat& P, MovedCols<N>& At) {
  using Col = Eigen::Matrix<double, N, 1>;
  auto c = [&P](int j) { return P.col(j).template head<N>(); };
  for (int r = 0; r < 3; ++r) {
    const Col x = b.v_th(r, 0) * c(kTh) + b.v_th(r, 1) * c(kTh + 1) + b.v_th(r, 2) * c(kTh + 2) +
                  b.v_ba(r, 0) * c(kBa) + b.v_ba(r, 1) * c(kBa + 1) + b.v_ba(r, 2) * c(kBa + 2);
    At.col(kV + r) = c(kV + r) + x;
    At.col(kP + r) = c(kP + r) + b.dt * (c(kV + r) + 0.5 * x);
    At.col(kTh + r) = b.th_th(r, 0) * c(kTh) + b.th_th(r, 1) * c(kTh + 1) + b.th_th(r, 2) * c(kTh + 2) +
                      b.th_bg(r, 0) * c(kBg) + b.th_bg(r, 1) * c(kBg + 1) + b.th_bg(r, 2) * c(kBg + 2);
  }
}

// P' = F P F^T. Its moved x moved corner is F[moved] At, formed on its upper triangle and
// mirrored; its moved x kept block is At[kept, :]^T (F's kept rows are unit rows, which also leave
// the kept x kept block as it is).
template <int N>
void multiply_into(const TransitionBlocks& b, const MovedCols<N>& At, ErrMat& P) {
  constexpr int kKeptN = N - kMoved;
  using Rows3x6 = Eigen::Matrix<double, 3, 6>;
  const Rows3x6 Y = b.v_th.lazyProduct(At.template block<3, 6>(kTh, kV)) + b.v_ba.lazyProduct(At.template block<3, 6>(kBa, kV));
  P.block<3, 6>(kV, kV) = At.template block<3, 6>(kV, kV) + Y;
  P.block<3, 6>(kP, kV) = At.template block<3, 6>(kP, kV) + b.dt * (At.template block<3, 6>(kV, kV) + 0.5 * Y);
  P.block<3, 3>(kP, kP) = At.template block<3, 3>(kP, kP) + b.dt * At.template block<3, 3>(kV, kP) +
                          b.p_th.lazyProduct(At.template block<3, 3>(kTh, kP)) + b.p_ba.lazyProduct(At.template block<3, 3>(kBa, kP));
  P.block<3, 3>(kTh, kTh) = b.th_th.lazyProduct(At.template block<3, 3>(kTh, kTh)) + b.th_bg.lazyProduct(At.template block<3, 3>(kBg, kTh));
  P.template block<kMoved, kKeptN>(0, kMoved) = At.template bottomRows<kKeptN>().transpose();
  P.template block<kKeptN, kMoved>(kMoved, 0) = At.template bottomRows<kKeptN>();
  for (int j = 0; j < kMoved; ++j)
    for (int i = j + 1; i < kMoved; ++i) P(i, j) = P(j, i);
}

template <int N>
void transform(const TransitionBlocks& b, ErrMat& P) {
  MovedCols<N> At;
  left_multiply<N>(b, P, At);
  multiply_into<N>(b, At, P);
}

void transform_active(const TransitionBlocks& b, int slots, ErrMat& P) {
  static_assert(kMaxAnchors == 8, "one case per slot count");
  switch (std::clamp(slots, 0, kMaxAnchors)) {
    case 0: return transform<kB + 0>(b, P);
    case 1: return transform<kB + 1>(b, P);
    case 2: return transform<kB + 2>(b, P);
    case 3: return transform<kB + 3>(b, P);
    case 4: return transform<kB + 4>(b, P);
    case 5: return transform<kB + 5>(b, P);
    case 6: return transform<kB + 6>(b, P);
    case 7: return transform<kB + 7>(b, P);
    default: return transform<kB + 8>(b, P);
  }
}

}  // namespace

StepAttitude step_attitude(const Nominal& x, const Vec3& gyro, double dt) {
  StepAttitude a;
  a.R = x.q.toRotationMatrix();
  a.wdt = (gyro - x.bg) * dt;
  a.dq = quat_exp(a.wdt);
  return a;
}

void propagate_nominal(Nominal& x, const StepAttitude& att, const Vec3& acc, double dt, double gravity) {
  const Vec3 a = att.R * (acc - x.ba) - Vec3(0.0, 0.0, gravity);
  x.p += x.v * dt + 0.5 * a * dt * dt;
  x.v += a * dt;
  x.q = (x.q * att.dq).normalized();
  x.t += dt;
}

void propagate_nominal(Nominal& x, const Vec3& acc, const Vec3& gyro, double dt, double gravity) {
  propagate_nominal(x, step_attitude(x, gyro, dt), acc, dt, gravity);
}

ErrMat transition_matrix(const Nominal& x, const Vec3& acc, const Vec3& gyro, double dt) {
  const TransitionBlocks b = transition_blocks(x, step_attitude(x, gyro, dt), acc, dt);
  ErrMat F = ErrMat::Identity();
  F.block<3, 3>(kP, kV) = Mat3::Identity() * dt;
  F.block<3, 3>(kP, kTh) = b.p_th;
  F.block<3, 3>(kP, kBa) = b.p_ba;
  F.block<3, 3>(kV, kTh) = b.v_th;
  F.block<3, 3>(kV, kBa) = b.v_ba;
  F.block<3, 3>(kTh, kTh) = b.th_th;
  F.block<3, 3>(kTh, kBg) = b.th_bg;
  return F;
}

ErrMat process_noise(const Nominal& x, double dt, const ImuNoiseDensities& n, const ParameterWalks& w, int slots) {
  ErrMat Q = ErrMat::Zero();
  add_process_noise(Q, x.q.toRotationMatrix(), dt, n, w, slots);
  return Q;
}

void propagate_covariance(ErrMat& P, const Nominal& x, const StepAttitude& att, const Vec3& acc, double dt,
                          const ImuNoiseDensities& n, const ParameterWalks& w, int slots) {
  transform_active(transition_blocks(x, att, acc, dt), slots, P);
  add_process_noise(P, att.R, dt, n, w, slots);
}

void propagate_covariance(ErrMat& P, const Nominal& x, const Vec3& acc, const Vec3& gyro, double dt,
                          const ImuNoiseDensities& n, const ParameterWalks& w, int slots) {
  propagate_covariance(P, x, step_attitude(x, gyro, dt), acc, dt, n, w, slots);
}

}  // namespace uwbfuse::fusion::state
