#pragma once
// The range-only output filter (no IMU, or use_imu = false): constant velocity, corrected by one
// raw range at a time at its own time (tight), state [p v b] with b the per-anchor range offsets
// (m) as random walks. Fixed size (6 + kMaxAnchors), no allocation per range.
// - Gate: chi-square per range; a rejected range leaves the state alone.
// - Recovery: after a run of rejected ranges (or half of a window of them) the covariance is
//   reopened around the current state
//   (never re-seeded from a per-epoch fix, which can be a mirror solution far away), so the
//   ranges pull it back inside the same basin; lost() says when reopening did not help, and the
//   engine then re-seeds it from a consistent run of fixes (reseed keeps the mirror side).
// - Coplanar anchors: the state is kept on one side of their plane (configured, else the side it
//   started on).
#include <Eigen/Core>
#include <cstdint>

#include "fusion/ekf/constant_velocity_filter.h"
#include "fusion/rangeonly/anchor_plane.h"

namespace uwbfuse::fusion::rangeonly {

class RangeOnlyFilter {
 public:
  static constexpr int kN = 6 + kMaxAnchors;
  using VecN = Eigen::Matrix<double, kN, 1>;
  using MatN = Eigen::Matrix<double, kN, kN>;

  void initialise(double t, const Vec3& p, const Mat3& p_cov, const ekf::ConstantVelocityConfig& c,
                  const AnchorPlane& plane);
  void reseed(double t, const Vec3& p, const Mat3& p_cov);
  bool initialised() const { return initialised_; }
  bool lost() const { return reopenings_ >= cfg_.reopenings_before_lost; }

  void predict(double t);
  // One range d (m, standard deviation sigma) to anchor number `index` (its offset state if
  // index < kMaxAnchors) at position `anchor`.
  ekf::UpdateResult update_range(const Vec3& anchor, int index, double d, double sigma);
  void update_height(double h);

  Vec3 position() const { return x_.head<3>(); }
  Vec3 velocity() const { return x_.segment<3>(3); }
  Mat3 position_cov() const { return P_.topLeftCorner<3, 3>(); }
  double offset(int index) const { return index >= 0 && index < kMaxAnchors ? x_(6 + index) : 0.0; }
  double time() const { return t_; }
  int resets() const { return resets_; }
  // Jumps a smoother must not smooth across: resets (reopenings, reseeds) and mirror reflections.
  int chain_breaks() const { return resets_ + reflections_; }

  // For the RTS smoother (fusion/smoother): the full state, and the last predict()'s transition
  // matrix (identity if time did not advance): F = [I dt*I 0; 0 I 0; 0 0 I].
  const VecN& state_vector() const { return x_; }
  const MatN& covariance() const { return P_; }
  MatN last_transition() const {
    MatN F = MatN::Identity();
    F.block<3, 3>(0, 3).diagonal().setConstant(last_dt_);
    return F;
  }

 private:
  void reopen();
  void keep_side();

  ekf::ConstantVelocityConfig cfg_;
  VecN x_ = VecN::Zero();
  MatN P_ = MatN::Identity();
  double t_ = 0.0;
  bool initialised_ = false;
  AnchorPlane plane_;
  double side_ = 0.0;  // +1 / -1: the side of plane_ the tag is kept on; 0: unconstrained
  int rejections_ = 0;  // consecutive
  std::uint32_t window_ = 0;  // the last ranges' outcomes, newest in bit 0 (1 = rejected)
  int window_n_ = 0;          // how many of them are in window_ (<= range_window)
  int reopenings_ = 0;        // covariance reopenings since the last healthy window
  int resets_ = 0;
  int reflections_ = 0;       // keep_side() reflections
  double last_dt_ = 0.0;      // s, the last predict()'s step
};

}  // namespace uwbfuse::fusion::rangeonly
