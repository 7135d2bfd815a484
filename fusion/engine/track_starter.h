#pragma once
// A track's start (or restart after it was lost) from the tag's last ranges: a robust
// multilateration (multilateration/robust_solver.h) of the ranges less the current offset
// estimates, and a covariance that carries the offsets' uncertainty into the position. A fix of
// ranges with additive errors e sits at truth + G e (G: the solver's sensitivity), and the
// ranges' offsets are e = A o with o = [c b] (A: which offset each range carries), so
//   p = fix - G A o_hat,   cov(p) = cov_fix + G A S_o A^T G^T,   cov(p, o) = -G A S_o.
// The offsets keep their estimate and covariance: they belong to the anchors, not to the track.
#include <span>

#include "fusion/engine/recent_ranges.h"
#include "fusion/filter/range_track.h"
#include "fusion/multilateration/robust_solver.h"

namespace uwbfuse::fusion::engine {

struct TrackStartInput {
  double t = 0.0;                // s, the new track's time
  double window = 0.4;           // s of recent ranges to use
  double motion_sigma = 1.0;     // m/s: how far the tag may move per second of window (sigma)
  const filter::RangeTrack* previous = nullptr;  // its offsets are kept
  bool hint_previous = false;                    // the previous position is one of the solver's starts
  double tag_height = std::numeric_limits<double>::quiet_NaN();
  int preferred_side = 0;
  // Priors of the offsets when there is no previous track.
  double sigma_c = 0.2;          // m
  double sigma_b = 0.05;         // m
  int slots = 0;                 // bias slots in use
  double sigma_velocity = 1.0;   // m/s
  double sigma_vertical_velocity = 0.5;  // m/s
};

struct TrackStart {
  bool ok = false;
  filter::RangeTrack::VecN x = filter::RangeTrack::VecN::Zero();
  filter::RangeTrack::MatN P = filter::RangeTrack::MatN::Zero();
  multilateration::RobustSolution fix;
};

TrackStart start_track(const TrackStartInput& in, const RecentRanges& recent, std::span<const Vec3> anchors,
                       const multilateration::AnchorGeometry& geometry);

}  // namespace uwbfuse::fusion::engine
