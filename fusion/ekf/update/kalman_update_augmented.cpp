// The augmented (per-anchor range bias) EKF update, declared in kalman_update.h; kept out of the
// headers so the 16-state update's translation units do not see its 24-state instantiations.
#include "fusion/ekf/update/kalman_update.h"

namespace uwbfuse::fusion::ekf {

template <int M>
UpdateResult kalman_update_augmented(State& s, const Eigen::Matrix<double, M, 1>& r,
                                     const Eigen::Matrix<double, M, kErr>& H,
                                     const Eigen::Matrix<double, M, kMaxAnchors>& Hb,
                                     const Eigen::Matrix<double, M, M>& R, double gate) {
  using AugMat = Eigen::Matrix<double, kAug, kAug>;
  AugMat P;
  P.template topLeftCorner<kErr, kErr>() = s.P;
  P.template topRightCorner<kErr, kMaxAnchors>() = s.bias.cross;
  P.template bottomLeftCorner<kMaxAnchors, kErr>() = s.bias.cross.transpose();
  P.template bottomRightCorner<kMaxAnchors, kMaxAnchors>() = s.bias.P;
  Eigen::Matrix<double, M, kAug> Ha;
  Ha << H, Hb;
  UpdateResult res;
  Eigen::Matrix<double, kAug, M> PHt, K;
  Eigen::Matrix<double, M, M> S;
  if (!detail::gain(P, r, Ha, R, gate, res, PHt, S, K)) return res;
  const Eigen::Matrix<double, kAug, 1> dx = K * r;
  detail::add_joseph_correction(P, K, S, PHt);
  inject(s.x, dx.template head<kErr>());
  s.bias.b += dx.template tail<kMaxAnchors>();
  // Attitude reset as in kalman_update: G = I but its attitude block (the b_k are additive).
  const Mat3 Gth = Mat3::Identity() - 0.5 * skew(dx.template segment<3>(kTh));
  const Eigen::Matrix<double, 3, kAug> rows = Gth.lazyProduct(P.template middleRows<3>(kTh));
  P.template middleRows<3>(kTh) = rows;
  const Eigen::Matrix<double, kAug, 3> cols = P.template middleCols<3>(kTh).lazyProduct(Gth.transpose());
  P.template middleCols<3>(kTh) = cols;
  symmetrize(P);
  s.P = P.template topLeftCorner<kErr, kErr>();
  s.bias.cross = P.template topRightCorner<kErr, kMaxAnchors>();
  s.bias.P = P.template bottomRightCorner<kMaxAnchors, kMaxAnchors>();
  res.accepted = true;
  return res;
}

template UpdateResult kalman_update_augmented<1>(State&, const Eigen::Matrix<double, 1, 1>&,
                                                 const Eigen::Matrix<double, 1, kErr>&,
                                                 const Eigen::Matrix<double, 1, kMaxAnchors>&,
                                                 const Eigen::Matrix<double, 1, 1>&, double);
template UpdateResult kalman_update_augmented<2>(State&, const Eigen::Matrix<double, 2, 1>&,
                                                 const Eigen::Matrix<double, 2, kErr>&,
                                                 const Eigen::Matrix<double, 2, kMaxAnchors>&,
                                                 const Eigen::Matrix<double, 2, 2>&, double);
template UpdateResult kalman_update_augmented<3>(State&, const Eigen::Matrix<double, 3, 1>&,
                                                 const Eigen::Matrix<double, 3, kErr>&,
                                                 const Eigen::Matrix<double, 3, kMaxAnchors>&,
                                                 const Eigen::Matrix<double, 3, 3>&, double);

}  // namespace uwbfuse::fusion::ekf
