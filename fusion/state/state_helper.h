#pragma once
// The one place an ImuState's covariance changes (in the spirit of OpenVINS's StateHelper):
// the covariance step, every measurement update (with the correction's injection and the
// attitude reset that goes with it), reopening states after a fault, and activating a bias slot.
// Filters hold an ImuState and call these; nothing else writes P.
#include "fusion/core/kalman.h"
#include "fusion/state/propagator.h"
#include "fusion/update/range_update.h"

namespace uwbfuse::fusion::state {

class StateHelper {
 public:
  // P <- F P F^T + Q over dt from the state x0 (the step's start), mean sample (acc, gyro).
  static void propagate(ImuState& s, const Nominal& x0, const Vec3& acc, const Vec3& gyro, double dt,
                        const ImuNoiseDensities& n, const ParameterWalks& w, int slots) {
    propagate_covariance(s.P, x0, acc, gyro, dt, n, w, slots);
  }
  // The same with the step's attitude terms already formed (one sample's step).
  static void propagate(ImuState& s, const Nominal& x0, const StepAttitude& att, const Vec3& acc, double dt,
                        const ImuNoiseDensities& n, const ParameterWalks& w, int slots) {
    propagate_covariance(s.P, x0, att, acc, dt, n, w, slots);
  }

  // An M-dimensional update: r = z - h(x), H = dh/d(dx), measurement covariance R; gate <= 0
  // disables the NIS gate.
  template <int M>
  static core::UpdateResult update(ImuState& s, const Eigen::Matrix<double, M, 1>& r,
                                   const Eigen::Matrix<double, M, kDim>& H, const Eigen::Matrix<double, M, M>& R,
                                   double gate) {
    core::UpdateResult res;
    Eigen::Matrix<double, kDim, M> PHt, K;
    Eigen::Matrix<double, M, M> S;
    if (!core::detail::gain(s.P, r, H, R, gate, res, PHt, S, K)) return res;
    const ErrVec dx = K * r;
    core::detail::add_joseph_correction(s.P, K, S, PHt);
    apply(s, dx);
    res.accepted = true;
    return res;
  }

  // The same for H = [0 I 0] at error state `first` (the measurement is M states themselves: a
  // zero velocity, a gyro bias): P H^T is P's columns, picked instead of multiplied.
  template <int M>
  static core::UpdateResult update_states(ImuState& s, const Eigen::Matrix<double, M, 1>& r, int first,
                                          const Eigen::Matrix<double, M, M>& R, double gate) {
    core::UpdateResult res;
    const Eigen::Matrix<double, kDim, M> PHt = s.P.middleCols(first, M);
    const Eigen::Matrix<double, M, M> S = PHt.middleRows(first, M) + R;
    Eigen::Matrix<double, kDim, M> K;
    if (!core::detail::gain_from(r, gate, res, PHt, S, K)) return res;
    const ErrVec dx = K * r;
    core::detail::add_joseph_correction(s.P, K, S, PHt);
    apply(s, dx);
    res.accepted = true;
    return res;
  }

  // One raw range (update/range_update.h): model(dx, h, H) at the state corrected by dx.
  template <class Model>
  static update::RangeUpdateResult update_range(ImuState& s, double z, double sigma, const update::RobustConfig& rc,
                                                const update::RangeUpdateOptions& opt, Model&& model) {
    ErrVec dx;
    const update::RangeUpdateResult r = update::robust_range_update<kDim>(s.P, z, sigma, rc, opt, kP, model, dx);
    if (r.accepted) apply(s, dx);
    return r;
  }

  // After a fault: states [first, first + count) get standard deviations sigma (their units)
  // and lose every correlation with the rest; their values are kept.
  static void reopen(ImuState& s, int first, int count, const double* sigma) {
    s.P.middleRows(first, count).setZero();
    s.P.middleCols(first, count).setZero();
    for (int i = 0; i < count; ++i) s.P(first + i, first + i) = sigma[i] * sigma[i];
  }

  // States [first, first + count) made `factor` times as uncertain (standard deviations),
  // keeping their correlations: a covariance too small for the residuals it meets.
  static void inflate(ImuState& s, int first, int count, double factor) {
    s.P.middleRows(first, count) *= factor;
    s.P.middleCols(first, count) *= factor;
  }

  // The position and velocity replaced by their mirror images through the plane (unit normal n,
  // through point c): x -> J x with J = I - 2 n n^T on p and v (P -> J P J^T on their rows and
  // columns; J is its own inverse and keeps P positive definite).
  static void reflect(ImuState& s, const Vec3& n, const Vec3& c) {
    const Mat3 J = Mat3::Identity() - 2.0 * n * n.transpose();
    s.x.p = c + J * (s.x.p - c);
    s.x.v = J * s.x.v;
    for (int first : {kP, kV}) {
      const Eigen::Matrix<double, 3, kDim> rows = J * s.P.middleRows<3>(first);
      s.P.middleRows<3>(first) = rows;
      const Eigen::Matrix<double, kDim, 3> cols = s.P.middleCols<3>(first) * J;
      s.P.middleCols<3>(first) = cols;
    }
    symmetrize(s.P);
  }

  // A filter's start: the whole covariance at once (the caller builds it, e.g. from the track's).
  static void initialise(ImuState& s, const ErrMat& P) {
    s.P = P;
    symmetrize(s.P);
  }

  // A new anchor's bias slot joins the state: b = value, variance sigma^2, uncorrelated (an
  // anchor's own bias is independent of what the filter has learnt; the common offset c holds
  // what all anchors share).
  static void activate_slot(ImuState& s, int slot, double value, double sigma) {
    const int i = kB + slot;
    s.x.b(slot) = value;
    s.P.row(i).setZero();
    s.P.col(i).setZero();
    s.P(i, i) = sigma * sigma;
  }

 private:
  // Injects dx, then resets the attitude error's covariance to the corrected attitude (first
  // order: G = I - [dth/2]x on the attitude block; every other error is additive). P is exactly
  // symmetric here, so only the attitude block, rounded differently on its two sides, is averaged.
  static void apply(ImuState& s, const ErrVec& dx) {
    inject(s.x, dx);
    const Mat3 G = Mat3::Identity() - 0.5 * skew(dx.segment<3>(kTh));
    const Eigen::Matrix<double, 3, kDim> rows = G.lazyProduct(s.P.middleRows<3>(kTh));
    const Mat3 block = rows.middleCols<3>(kTh).lazyProduct(G.transpose());
    s.P.middleRows<3>(kTh) = rows;
    s.P.middleCols<3>(kTh) = rows.transpose();
    s.P.block<3, 3>(kTh, kTh) = 0.5 * (block + block.transpose());
  }
};

}  // namespace uwbfuse::fusion::state
