#pragma once
// The UWB/IMU filter's range model. A range d to anchor a, stamped t on the UWB clock, is
//   d = |p + R l + v D - a| + c + b_slot + n,   D = t - t_state + td
// with l the antenna's lever arm (state/lever_arm.h), t_state the filter's time on the IMU's
// clock and td the IMU's time offset (imu_state.h): the antenna's position D seconds after the
// state, to first order in D (D is the time offset plus at most one IMU sample period).
// Jacobian row: p: u^T, v: D u^T, th: -u^T R [l]x, td: u^T v, c: 1, b_slot: 1 (D and v in the
// motion term at the linearisation point of the update, not of the iteration).
#include "fusion/state/lever_arm.h"
#include "fusion/state/state_helper.h"

namespace uwbfuse::fusion::update {

struct RangeObservation {
  Vec3 anchor = Vec3::Zero();  // m
  int slot = -1;               // bias slot of the anchor (-1: none)
  double d = 0.0;              // m
  double t = 0.0;              // s, UWB clock
  double sigma = 0.05;         // m, diagnostics included
};

// h and H at x (+) dx.
inline void imu_range_model(const state::Nominal& x0, const Vec3& lever, const RangeObservation& o,
                            const state::ErrVec& dx, double& h, Eigen::Matrix<double, 1, state::kDim>& H) {
  using namespace state;
  const Vec3 p = x0.p + dx.segment<3>(kP);
  const Vec3 v = x0.v + dx.segment<3>(kV);
  const Quat q = dx.segment<3>(kTh).isZero() ? x0.q : Quat((x0.q * quat_exp(dx.segment<3>(kTh))).normalized());
  // The motion term v D is kept linear in the errors (the product dv dtd dropped): an iterated
  // update re-linearising it adds a correction of one sign, proportional to the squared residual,
  // which the weakly observable td collects range after range.
  const double D = o.t - x0.t + x0.td;
  const Vec3 motion = v * D + x0.v * dx(kTd);
  const Vec3 Rl = q * lever;
  const Vec3 diff = p + Rl + motion - o.anchor;
  const double rho = diff.norm();
  double offset = x0.c + dx(kC);
  if (o.slot >= 0) offset += x0.b(o.slot) + dx(kB + o.slot);
  h = rho + offset;
  H.setZero();
  H(kC) = 1.0;
  if (o.slot >= 0) H(kB + o.slot) = 1.0;
  if (rho < 1e-9) return;  // on the anchor: no direction to correct
  const Eigen::RowVector3d u = (diff / rho).transpose();
  H.segment<3>(kP) = u;
  H.segment<3>(kV) = D * u;
  if (!lever.isZero()) H.segment<3>(kTh) = -u * (q.toRotationMatrix() * skew(lever));
  H(kTd) = u.dot(x0.v);
}

}  // namespace uwbfuse::fusion::update
