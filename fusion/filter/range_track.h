#pragma once
// The range-only track: a 3D constant-velocity filter on raw ranges, one at a time, with the tag's
// common range offset and the per-anchor biases as states. It runs for every tag whatever the
// IMU does: it is the fused output without an IMU (or while the IMU filter is not trusted), the
// state the IMU filter starts from, and the reference the IMU filter is checked against.
//   state [p v c b]: p, v (m, m/s; anchors' frame), c (m, every range), b (m, one per bias slot)
//   dynamics: white acceleration (horizontal and vertical densities), c and b random walks
//   range:    d = |p + v D - a| + c + b_slot + n,  D = t_range - t_state (0 after predict)
// Fixed size, no allocation per range. Every covariance change is in this class's update
// methods (its own StateHelper: the state is linear, so no injection or reset is needed).
#include <Eigen/Core>

#include "fusion/core/kalman.h"
#include "fusion/update/range_update.h"
#include "fusion/update/updater_range.h"

namespace uwbfuse::fusion::filter {

struct TrackConfig {
  // A walking person or a driven cart: accelerations of ~1 m/s^2 over ~1 s, so q ~ 0.5 m^2/s^3
  // horizontally; a tag that may fly or be lifted needs some vertical freedom too.
  double accel_psd_horizontal = 1.0;  // m^2/s^3
  double accel_psd_vertical = 0.2;    // m^2/s^3
  double init_sigma_velocity = 1.0;   // m/s: the tag may already be moving
  double init_sigma_vertical_velocity = 0.5;  // m/s
  double offset_rw = 1e-4;            // m/sqrt(s), c
  double bias_rw = 1e-4;              // m/sqrt(s), each b
  double zupt_sigma = 0.01;           // m/s, v = 0 while the IMU says still
  double height_sigma = 0.005;        // m, the known-height pseudo-measurement
  // m, added in quadrature to every range's sigma: between two ranges a real tag does not move
  // as a white-acceleration model says (it turns, brakes, is carried), and that shows up in the
  // range residuals as noise the IMU filter, which measures the motion, does not have.
  double model_sigma = 0.15;
};

class RangeTrack {
 public:
  static constexpr int kP = 0, kV = 3, kC = 6, kB = 7;
  static constexpr int kN = kB + kMaxAnchors;  // 15
  using VecN = Eigen::Matrix<double, kN, 1>;
  using MatN = Eigen::Matrix<double, kN, kN>;

  // The track starts (or restarts) at x with covariance P (the initialiser builds both, the
  // offsets' part included).
  void initialise(double t, const VecN& x, const MatN& P, const TrackConfig& c);
  bool initialised() const { return initialised_; }

  void predict(double t);
  update::RangeUpdateResult update_range(const update::RangeObservation& o, const update::RobustConfig& rc,
                                         const update::RangeUpdateOptions& opt);
  core::UpdateResult update_zero_velocity();
  core::UpdateResult update_height(double h);
  // Position and velocity uncertainty reopened around the current state (sigmas m, m/s), their
  // correlations cut: a track the ranges disagree with is pulled back inside the same basin.
  void reopen(double sigma_position, double sigma_velocity);
  // Position and velocity made `factor` times as uncertain, correlations kept.
  void inflate(double factor);
  // Position and velocity replaced by their mirror images through a plane (unit normal n, point c).
  void reflect(const Vec3& n, const Vec3& c);
  // A new anchor's bias slot joins, uncorrelated.
  void activate_slot(int slot, double value, double sigma);

  double time() const { return t_; }
  Vec3 position() const { return x_.segment<3>(kP); }
  Vec3 velocity() const { return x_.segment<3>(kV); }
  Mat3 position_cov() const { return P_.block<3, 3>(kP, kP); }
  const VecN& state_vector() const { return x_; }
  const MatN& covariance() const { return P_; }
  // The last predict's transition (identity if time did not advance): F = [I dt*I 0; 0 I 0; 0 0 I].
  MatN last_transition() const;
  // Initialisations and jumps of the state so far (reopened, inflated, reflected, a slot
  // activated): the smoother links nodes only within one generation.
  int generation() const { return generation_; }

 private:
  TrackConfig cfg_;
  VecN x_ = VecN::Zero();
  MatN P_ = MatN::Identity();
  double t_ = 0.0;
  double last_dt_ = 0.0;
  bool initialised_ = false;
  int generation_ = 0;
};

}  // namespace uwbfuse::fusion::filter
