#pragma once
// A position from a handful of ranges taken close together in time, robust to NLOS outliers,
// valid for any anchor layout, with no initial guess needed: the UWB-only fix of a ranging
// cycle, and the start (or restart) of a tag's track.
// - Starts: the caller's hint (and its mirror through the anchors' plane), the linear LS of the
//   latest range per anchor (3D, or in the plane of coplanar anchors with the height from the
//   first sphere, on both sides), the anchors' centroid on both sides.
// - From each start, Gauss-Newton with Cauchy IRLS weights (scale 2.5 sigma: an NLOS range of
//   several sigma loses its pull) and a Levenberg damping term, so singular directions (a tag in
//   the plane of coplanar anchors, a corridor) stay where they are instead of running away.
// - The candidate with the least robust cost wins; a tie (within kAmbiguousCost) with a distant
//   candidate goes to the one nearest the hint, else (a position and its mirror through the
//   plane of coplanar anchors) to the caller's preferred side of the plane.
// - Covariance (J^T W J + prior)^-1 scaled up by the weighted residual when that is above 1,
//   and the fix's sensitivity G to each range's additive error (so a track started from it can
//   carry the range offsets' uncertainty into its position).
#include <array>
#include <limits>

#include "fusion/multilateration/anchor_geometry.h"
#include "fusion/multilateration/dop.h"

namespace uwbfuse::fusion::multilateration {

inline constexpr int kMaxWindow = 32;  // ranges one solve can take

struct WindowRange {
  Vec3 anchor = Vec3::Zero();  // m
  int anchor_index = 0;        // distinct anchors are counted by index
  double d = 0.0;              // m, already corrected by the caller's offset estimates
  double sigma = 0.1;          // m
  double dt = 0.0;             // s, the range's time minus the solution's reference time (the caller widens sigma by the motion it allows)
};

struct RobustSolveInput {
  std::array<WindowRange, kMaxWindow> ranges{};
  int n = 0;
  bool has_hint = false;
  Vec3 hint = Vec3::Zero();           // m
  double tag_height = std::numeric_limits<double>::quiet_NaN();  // m; finite: z is known
  int preferred_side = 0;             // +1 / -1 (of AnchorGeometry::normal) for a mirror tie; 0: none
  void add(const WindowRange& r) {
    if (n < kMaxWindow) ranges[n++] = r;
  }
};

struct RobustSolution {
  bool ok = false;
  Vec3 p = Vec3::Zero();      // m
  Mat3 cov = Mat3::Zero();    // m^2
  double scale = 1.0;         // weighted RMS of the normalised residuals (>= 1 inflates cov)
  int inliers = 0;            // ranges within 3 sigma
  int anchors = 0;            // distinct anchors among them
  bool mirror_tie = false;    // a distant position (the mirror, a reflection) fitted as well: the hint or preferred_side chose
  Dop dop;
  // dp / d(error of range i) for the ranges in input order (m/m): fix = truth + G e.
  Eigen::Matrix<double, 3, kMaxWindow> G = Eigen::Matrix<double, 3, kMaxWindow>::Zero();
};

inline constexpr double kAmbiguousCost = 4.0;  // robust cost units (about chi-square)

RobustSolution robust_solve(const RobustSolveInput& in, const AnchorGeometry& geometry);

}  // namespace uwbfuse::fusion::multilateration
