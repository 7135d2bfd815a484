#include "fusion/sim/spline_path.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace uwbfuse::fusion::sim {
namespace {

// Uniform cubic B-spline basis on one span, w in [0, 1], and its first two derivatives.
template <class T>
void basis(const T& w, T b[4]) {
  const T w2 = w * w, w3 = w2 * w;
  const T one_minus = T(1.0) - w;
  b[0] = one_minus * one_minus * one_minus / 6.0;
  b[1] = (3.0 * w3 - 6.0 * w2 + T(4.0)) / 6.0;
  b[2] = (-3.0 * w3 + 3.0 * w2 + 3.0 * w + T(1.0)) / 6.0;
  b[3] = w3 / 6.0;
}
template <class T>
void basis_d1(const T& w, T b[4]) {
  const T w2 = w * w;
  const T one_minus = T(1.0) - w;
  b[0] = -0.5 * one_minus * one_minus;
  b[1] = 1.5 * w2 - 2.0 * w;
  b[2] = -1.5 * w2 + w + T(0.5);
  b[3] = 0.5 * w2;
}
void basis_d2(double w, double b[4]) {
  b[0] = 1.0 - w;
  b[1] = 3.0 * w - 2.0;
  b[2] = -3.0 * w + 1.0;
  b[3] = w;
}

}  // namespace

SplinePath::SplinePath(const std::vector<Vec2>& corners, double spacing, double corner_spacing, double corner_zone) {
  if (corners.size() < 2 || !(spacing > 0.0)) throw std::invalid_argument("SplinePath: need two corners and a spacing");
  if (!(corner_spacing > 0.0)) corner_spacing = spacing;
  std::vector<Vec2> pts{corners.front()};
  for (std::size_t i = 1; i < corners.size(); ++i) {
    const Vec2 d = corners[i] - corners[i - 1];
    const double L = d.norm();
    if (!(L > 1e-9)) throw std::invalid_argument("SplinePath: repeated corner");
    const bool inner_start = i > 1, inner_end = i + 1 < corners.size();
    // Spacing at distance s along this run: corner_spacing at an inner corner, growing linearly
    // to `spacing` over corner_zone.
    auto h = [&](double s) {
      double near = 1e300;
      if (inner_start) near = std::min(near, s);
      if (inner_end) near = std::min(near, L - s);
      if (!(corner_zone > 0.0)) return spacing;
      return corner_spacing + (spacing - corner_spacing) * std::min(1.0, near / corner_zone);
    };
    std::vector<double> at;
    for (double s = 0.0; s < L - 1e-9;) {
      s += h(s);
      at.push_back(s);
    }
    // Stretch to end exactly on the corner; drop a last step much shorter than the rest.
    if (at.size() > 1 && L - at[at.size() - 2] < 0.5 * h(L)) at.pop_back();
    const double stretch = L / at.back();
    for (const double s : at) pts.push_back(corners[i - 1] + d * (std::min(s * stretch, L) / L));
  }
  ctrl_.reserve(pts.size() + 2);
  ctrl_.push_back(2.0 * pts[0] - pts[1]);
  ctrl_.insert(ctrl_.end(), pts.begin(), pts.end());
  ctrl_.push_back(2.0 * pts.back() - pts[pts.size() - 2]);
}

int SplinePath::span_of(double u) const {
  const int n = static_cast<int>(ctrl_.size()) - 3;
  return std::clamp(static_cast<int>(std::floor(u)), 0, n - 1);
}

void SplinePath::eval(const Jet& u, Jet& x, Jet& y) const {
  const int i = span_of(u.value());
  const Jet w = u - Jet(static_cast<double>(i));
  Jet b[4];
  basis(w, b);
  x = Jet(0.0);
  y = Jet(0.0);
  for (int k = 0; k < 4; ++k) {
    x += b[k] * ctrl_[i + k].x();
    y += b[k] * ctrl_[i + k].y();
  }
}

void SplinePath::tangent(const Jet& u, Jet& dx, Jet& dy) const {
  const int i = span_of(u.value());
  const Jet w = u - Jet(static_cast<double>(i));
  Jet b[4];
  basis_d1(w, b);
  dx = Jet(0.0);
  dy = Jet(0.0);
  for (int k = 0; k < 4; ++k) {
    dx += b[k] * ctrl_[i + k].x();
    dy += b[k] * ctrl_[i + k].y();
  }
}

Vec2 SplinePath::point(double u) const {
  const int i = span_of(u);
  double b[4];
  basis(u - i, b);
  Vec2 r = Vec2::Zero();
  for (int k = 0; k < 4; ++k) r += b[k] * ctrl_[i + k];
  return r;
}

Vec2 SplinePath::d1(double u) const {
  const int i = span_of(u);
  double b[4];
  basis_d1(u - i, b);
  Vec2 r = Vec2::Zero();
  for (int k = 0; k < 4; ++k) r += b[k] * ctrl_[i + k];
  return r;
}

Vec2 SplinePath::d2(double u) const {
  const int i = span_of(u);
  double b[4];
  basis_d2(u - i, b);
  Vec2 r = Vec2::Zero();
  for (int k = 0; k < 4; ++k) r += b[k] * ctrl_[i + k];
  return r;
}

double SplinePath::start_heading() const {
  const Vec2 d = d1(0.0);
  return std::atan2(d.y(), d.x());
}
double SplinePath::end_heading() const {
  const Vec2 d = d1(spans());
  return std::atan2(d.y(), d.x());
}

}  // namespace uwbfuse::fusion::sim
