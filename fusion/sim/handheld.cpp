#include "fusion/sim/handheld.h"

#include <cmath>
#include <numbers>

#include "fusion/sim/random.h"

namespace uwbfuse::fusion::sim {

namespace {
constexpr double kTwoPi = 2.0 * std::numbers::pi;
}

Site handheld_site() {
  // On walls, shelves and the ceiling edge: heights from 0.5 to 2.7 m.
  return Site{{Vec3(0.20, 0.20, 2.60), Vec3(4.50, 0.15, 1.10), Vec3(8.80, 0.30, 2.30), Vec3(8.85, 6.80, 0.80),
               Vec3(4.60, 6.85, 2.70), Vec3(0.15, 6.70, 1.50), Vec3(0.10, 3.40, 0.50)},
              {}};
}

HandheldMotion::HandheldMotion(const HandheldConfig& c, std::uint64_t seed) : cfg_(c) {
  Rng rng(seed);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * rng.uniform(); };
  direction_ = rng.uniform() < 0.5 ? 1.0 : -1.0;
  theta0_ = uniform(0.0, kTwoPi);
  speed_f_ = uniform(0.04, 0.07);
  speed_phase_ = uniform(0.0, kTwoPi);
  const double deg = std::numbers::pi / 180.0;
  // Two components per axis: a slow sweep and a faster wobble, frequencies +-15 % from the seed.
  auto make = [&](Wave (&w)[2], double amp, double f_slow, double f_fast) {
    w[0] = {amp * uniform(0.8, 1.2), f_slow * uniform(0.85, 1.15), uniform(0.0, kTwoPi)};
    w[1] = {0.35 * amp * uniform(0.8, 1.2), f_fast * uniform(0.85, 1.15), uniform(0.0, kTwoPi)};
  };
  make(fwd_, c.wave_m, 0.55, 1.3);
  make(side_, 1.25 * c.wave_m, 0.37, 1.1);
  make(up_, 0.8 * c.wave_m, 0.71, 1.6);
  make(yaw_, 1.2 * c.wave_deg * deg, 0.23, 0.67);
  make(pitch_, 0.8 * c.wave_deg * deg, 0.31, 1.3);
  make(roll_, c.wave_deg * deg, 0.27, 0.93);
}

Jet HandheldMotion::wave(const Wave& w, const Jet& t) { return w.a * sin(kTwoPi * w.f * t + Jet(w.phase)); }

JetPose HandheldMotion::pose(const Jet& t) const {
  // Walker on the ellipse; the angle's rate varies slowly so the walking speed does too.
  const double mean_radius = 0.5 * (cfg_.radius_x_m + cfg_.radius_y_m);
  const double w0 = cfg_.walk_speed / mean_radius;  // rad/s
  const Jet theta = Jet(theta0_) + direction_ * (w0 * t + cfg_.speed_variation * w0 / (kTwoPi * speed_f_) *
                                                             sin(kTwoPi * speed_f_ * t + Jet(speed_phase_)));
  Jet s, c;
  sincos(theta, s, c);
  const Jet x = Jet(cfg_.centre.x()) + cfg_.radius_x_m * c;
  const Jet y = Jet(cfg_.centre.y()) + cfg_.radius_y_m * s;
  const Jet heading = atan2(direction_ * cfg_.radius_y_m * c, -direction_ * cfg_.radius_x_m * s);
  Jet sh, ch;
  sincos(heading, sh, ch);
  // The rig in the walker's frame (forward, left, up), then into the world.
  const Jet fwd = Jet(cfg_.reach_m) + wave(fwd_[0], t) + wave(fwd_[1], t);
  const Jet left = wave(side_[0], t) + wave(side_[1], t);
  const Jet up = Jet(cfg_.rig_height_m) + wave(up_[0], t) + wave(up_[1], t) +
                 cfg_.bob_m * sin(kTwoPi * cfg_.step_hz * t);
  JetPose out;
  out.p = {x + ch * fwd - sh * left, y + sh * fwd + ch * left, up};
  const Jet yaw = heading + wave(yaw_[0], t) + wave(yaw_[1], t);
  const Jet pitch = wave(pitch_[0], t) + wave(pitch_[1], t);
  const Jet roll = wave(roll_[0], t) + wave(roll_[1], t);
  out.R = rot_z(yaw) * rot_y(pitch) * rot_x(roll);
  return out;
}

}  // namespace uwbfuse::fusion::sim
