#pragma once
// Helpers for the site-scenario tests: run a scenario into vectors, and an independent strapdown
// integrator (RK4 on the quaternion, velocity and position, with the IMU samples interpolated by
// cubic Lagrange polynomials at the RK stages) to check that the IMU reproduces the truth.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <vector>

#include "fusion/sim/site_scenario.h"

namespace uwbfuse::fusion::sim::testing {

struct Run {
  std::vector<SiteEvent> truth, imu, ranges, anchor_ranges;
  std::vector<SiteEvent> all;
};

inline Run run(SiteKind kind, const SiteScenarioConfig& c) {
  SiteScenario sc(kind, c);
  Run r;
  SiteEvent ev;
  while (sc.next(ev)) {
    r.all.push_back(ev);
    switch (ev.kind) {
      case SiteEvent::Kind::Truth: r.truth.push_back(ev); break;
      case SiteEvent::Kind::Imu: r.imu.push_back(ev); break;
      case SiteEvent::Kind::Range: r.ranges.push_back(ev); break;
      case SiteEvent::Kind::AnchorRange: r.anchor_ranges.push_back(ev); break;
    }
  }
  return r;
}

struct ImuPoint {
  double t;  // true time, s
  Vec3 acc, gyro;
};

// Cubic Lagrange interpolation of the samples around t (non-uniform times are fine).
inline void interpolate(const std::vector<ImuPoint>& s, std::size_t i, double t, Vec3& acc, Vec3& gyro) {
  // The four samples i-1 .. i+2, shifted inwards at the ends.
  std::size_t a = i == 0 ? 0 : i - 1;
  if (a + 3 >= s.size()) a = s.size() - 4;
  acc.setZero();
  gyro.setZero();
  for (std::size_t j = a; j < a + 4; ++j) {
    double w = 1.0;
    for (std::size_t m = a; m < a + 4; ++m)
      if (m != j) w *= (t - s[m].t) / (s[j].t - s[m].t);
    acc += w * s[j].acc;
    gyro += w * s[j].gyro;
  }
}

struct NavState {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  // body -> world
  Vec3 v = Vec3::Zero(), p = Vec3::Zero();
};

// One RK4 step of q' = q (0, w) / 2, v' = R f - g z, p' = v from samples i to i + 1.
inline NavState strapdown_step(const NavState& x, const std::vector<ImuPoint>& s, std::size_t i, double g) {
  const double t0 = s[i].t, h = s[i + 1].t - s[i].t;
  auto deriv = [&](const NavState& y, double t, NavState& dy) {
    Vec3 f, w;
    interpolate(s, i, t, f, w);
    const Eigen::Quaterniond wq(0.0, w.x(), w.y(), w.z());
    dy.q.coeffs() = 0.5 * (y.q * wq).coeffs();
    dy.v = y.q.normalized().toRotationMatrix() * f - Vec3(0.0, 0.0, g);
    dy.p = y.v;
  };
  auto add = [](const NavState& y, const NavState& dy, double k) {
    NavState r;
    r.q.coeffs() = y.q.coeffs() + k * dy.q.coeffs();
    r.v = y.v + k * dy.v;
    r.p = y.p + k * dy.p;
    return r;
  };
  NavState k1, k2, k3, k4;
  deriv(x, t0, k1);
  deriv(add(x, k1, h / 2), t0 + h / 2, k2);
  deriv(add(x, k2, h / 2), t0 + h / 2, k3);
  deriv(add(x, k3, h), t0 + h, k4);
  NavState r;
  r.q.coeffs() = x.q.coeffs() + h / 6 * (k1.q.coeffs() + 2 * k2.q.coeffs() + 2 * k3.q.coeffs() + k4.q.coeffs());
  r.q.normalize();
  r.v = x.v + h / 6 * (k1.v + 2 * k2.v + 2 * k3.v + k4.v);
  r.p = x.p + h / 6 * (k1.p + 2 * k2.p + 2 * k3.p + k4.p);
  return r;
}

// Singular values (descending) of the anchors' centred coordinates.
inline Vec3 centred_singular_values(std::span<const Vec3> anchors) {
  Vec3 mean = Vec3::Zero();
  for (const auto& a : anchors) mean += a;
  mean /= static_cast<double>(anchors.size());
  Eigen::MatrixXd M(anchors.size(), 3);
  for (std::size_t i = 0; i < anchors.size(); ++i) M.row(i) = (anchors[i] - mean).transpose();
  return Eigen::JacobiSVD<Eigen::MatrixXd>(M).singularValues();
}

inline constexpr SiteKind kAllKinds[] = {SiteKind::CeilingCart, SiteKind::Drone, SiteKind::Hall, SiteKind::Corridor,
                                         SiteKind::Handheld};

}  // namespace uwbfuse::fusion::sim::testing
