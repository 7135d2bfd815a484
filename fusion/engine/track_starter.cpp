#include "fusion/engine/track_starter.h"

#include <cmath>

namespace uwbfuse::fusion::engine {

namespace ml = multilateration;
using Track = filter::RangeTrack;

TrackStart start_track(const TrackStartInput& in, const RecentRanges& recent, std::span<const Vec3> anchors,
                       const ml::AnchorGeometry& geometry) {
  TrackStart out;
  constexpr int kO = 1 + kMaxAnchors;  // offsets o = [c b_0 .. b_7]
  Eigen::Matrix<double, kO, 1> o = Eigen::Matrix<double, kO, 1>::Zero();
  Eigen::Matrix<double, kO, kO> So = Eigen::Matrix<double, kO, kO>::Zero();
  if (in.previous && in.previous->initialised()) {
    o = in.previous->state_vector().segment<kO>(Track::kC);
    So = in.previous->covariance().block<kO, kO>(Track::kC, Track::kC);
  } else {
    So(0, 0) = in.sigma_c * in.sigma_c;
    for (int k = 0; k < in.slots && k < kMaxAnchors; ++k) So(1 + k, 1 + k) = in.sigma_b * in.sigma_b;
  }

  ml::RobustSolveInput sin;
  sin.tag_height = in.tag_height;
  sin.preferred_side = in.preferred_side;
  if (in.hint_previous && in.previous && in.previous->initialised()) {
    sin.has_hint = true;
    sin.hint = in.previous->position();
  }
  Eigen::Matrix<double, ml::kMaxWindow, kO> A = Eigen::Matrix<double, ml::kMaxWindow, kO>::Zero();
  for (int i = 0; i < recent.size() && sin.n < ml::kMaxWindow; ++i) {
    const RecentRange& r = recent.newest(i);
    const double dt = r.t - in.t;
    if (dt < -in.window) break;
    if (r.anchor < 0 || r.anchor >= static_cast<int>(anchors.size())) continue;
    ml::WindowRange w;
    w.anchor = anchors[r.anchor];
    w.anchor_index = r.anchor;
    const double offset = o(0) + (r.slot >= 0 ? o(1 + r.slot) : 0.0);
    w.d = r.d - offset;
    w.dt = dt;
    const double motion = in.motion_sigma * dt;
    w.sigma = std::sqrt(r.sigma * r.sigma + motion * motion);
    A(sin.n, 0) = 1.0;
    if (r.slot >= 0) A(sin.n, 1 + r.slot) = 1.0;
    sin.add(w);
  }
  out.fix = ml::robust_solve(sin, geometry);
  if (!out.fix.ok) return out;

  const Eigen::Matrix<double, 3, kO> GA = out.fix.G.leftCols(sin.n) * A.topRows(sin.n);
  out.x.segment<3>(Track::kP) = out.fix.p;
  out.x.segment<kO>(Track::kC) = o;
  out.P.block<3, 3>(Track::kP, Track::kP) = out.fix.cov + GA * So * GA.transpose();
  out.P.block<3, kO>(Track::kP, Track::kC) = -GA * So;
  out.P.block<kO, 3>(Track::kC, Track::kP) = (-GA * So).transpose();
  out.P.block<kO, kO>(Track::kC, Track::kC) = So;
  out.P.block<3, 3>(Track::kV, Track::kV).diagonal() << in.sigma_velocity * in.sigma_velocity,
      in.sigma_velocity * in.sigma_velocity, in.sigma_vertical_velocity * in.sigma_vertical_velocity;
  out.ok = true;
  return out;
}

}  // namespace uwbfuse::fusion::engine
