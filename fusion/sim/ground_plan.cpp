#include "fusion/sim/ground_plan.h"

#include <algorithm>
#include <cmath>
#include <numbers>


namespace uwbfuse::fusion::sim {
namespace {

double wrap(double a) { return std::remainder(a, 2.0 * std::numbers::pi); }

}  // namespace

GroundPlan::GroundPlan(const Vec2& start, double z, double yaw, const GroundLimits& limits)
    : lim_(limits), xy_(start), z_(z), yaw_(yaw) {}

void GroundPlan::stop(double seconds) {
  if (!(seconds > 0.0)) return;
  segs_.push_back({Kind::Stop, t_end_, seconds, xy_, z_, yaw_, {}});
  t_end_ += seconds;
}

void GroundPlan::turn_to(double heading) {
  const double delta = wrap(heading - yaw_);
  if (std::abs(delta) < 1e-9) return;
  Segment s{Kind::Turn, t_end_, 0.0, xy_, z_, yaw_, CruiseProfile(std::abs(delta), lim_.max_yaw_rate, lim_.max_yaw_accel)};
  s.T = s.profile.duration();
  s.sign = delta > 0.0 ? 1.0 : -1.0;
  segs_.push_back(s);
  t_end_ += s.T;
  yaw_ = yaw_ + delta;
}

void GroundPlan::lift_to(double z) {
  const double dz = z - z_;
  if (std::abs(dz) < 1e-9) return;
  Segment s{Kind::Lift, t_end_, 0.0, xy_, z_, yaw_, CruiseProfile(std::abs(dz), lim_.max_lift_speed, lim_.max_lift_accel)};
  s.T = s.profile.duration();
  s.sign = dz > 0.0 ? 1.0 : -1.0;
  segs_.push_back(s);
  t_end_ += s.T;
  z_ = z;
}

void GroundPlan::append(const GroundPlan& next) {
  const int path_base = static_cast<int>(paths_.size());
  paths_.insert(paths_.end(), next.paths_.begin(), next.paths_.end());
  for (Segment s : next.segs_) {
    s.t0 += t_end_;
    if (s.path >= 0) s.path += path_base;
    segs_.push_back(s);
  }
  t_end_ += next.t_end_;
  xy_ = next.xy_;
  z_ = next.z_;
  yaw_ = next.yaw_;
}

CruiseProfile GroundPlan::drive_profile(const SplinePath& path) const {
  const double N = path.spans();
  double c1_max = 0.0;
  for (int i = 0; i <= 200 * static_cast<int>(N); ++i) c1_max = std::max(c1_max, path.d1(i / 200.0).norm());
  // In u: cruise rate and ramp acceleration from the fastest part of the path, then both scaled
  // down until the whole move (corners included) is within max_accel.
  double rate = lim_.max_speed / c1_max, accel = lim_.max_accel / c1_max;
  CruiseProfile prof(N, rate, accel);
  for (int iter = 0; iter < 60; ++iter) {
    prof = CruiseProfile(N, rate, accel);
    double a_peak = 0.0;
    const int samples = std::max(2000, static_cast<int>(prof.duration() * 200.0));
    for (int i = 1; i < samples; ++i) {
      const Jet u = prof.at(Jet::variable(prof.duration() * i / samples));
      const Vec2 a = path.d2(u.d(0)) * (u.d(1) * u.d(1)) + path.d1(u.d(0)) * u.d(2);
      a_peak = std::max(a_peak, a.norm());
    }
    if (a_peak <= lim_.max_accel) break;
    const double f = lim_.max_accel / a_peak;
    rate *= std::sqrt(f) * 0.995;  // the centripetal part goes with rate^2
    accel *= f * 0.995;            // the tangential part with the ramp's acceleration
  }
  return prof;
}

void GroundPlan::drive(const SplinePath& path, bool reverse) {
  const double heading = path.start_heading() + (reverse ? std::numbers::pi : 0.0);
  turn_to(heading);
  paths_.push_back(path);
  Segment s{Kind::Drive, t_end_, 0.0, xy_, z_, yaw_, drive_profile(path)};
  s.T = s.profile.duration();
  s.path = static_cast<int>(paths_.size()) - 1;
  s.reverse = reverse;
  segs_.push_back(s);
  t_end_ += s.T;
  xy_ = path.point(path.spans());
  yaw_ = path.end_heading() + (reverse ? std::numbers::pi : 0.0);
}

void GroundPlan::pose(const Jet& t, JVec3& p, Jet& yaw) const {
  if (segs_.empty() || t.value() >= t_end_) {
    p = {Jet(xy_.x()), Jet(xy_.y()), Jet(z_)};
    yaw = Jet(yaw_);
    return;
  }
  auto it = std::upper_bound(segs_.begin(), segs_.end(), t.value(),
                             [](double tt, const Segment& s) { return tt < s.t0; });
  const Segment& s = it == segs_.begin() ? segs_.front() : *(it - 1);
  const Jet along = s.profile.at(t - Jet(s.t0));
  p = {Jet(s.xy.x()), Jet(s.xy.y()), Jet(s.z)};
  yaw = Jet(s.yaw);
  switch (s.kind) {
    case Kind::Stop:
      break;
    case Kind::Turn:
      yaw = Jet(s.yaw) + s.sign * along;
      break;
    case Kind::Lift:
      p[2] = Jet(s.z) + s.sign * along;
      break;
    case Kind::Drive: {
      const SplinePath& path = paths_[s.path];
      const Jet& u = along;
      Jet dx, dy;
      path.eval(u, p[0], p[1]);
      path.tangent(u, dx, dy);
      // Heading = the tangent's direction (R only uses its cosine and sine, so the branch
      // atan2 picks does not matter; its derivatives are exact).
      yaw = atan2(dy, dx);
      if (s.reverse) yaw = yaw + Jet(std::numbers::pi);
      break;
    }
  }
}

JetPose GroundMotion::pose(const Jet& t) const {
  JetPose out;
  Jet yaw;
  plan_.pose(t, out.p, yaw);
  out.R = rot_z(yaw);
  return out;
}

}  // namespace uwbfuse::fusion::sim
