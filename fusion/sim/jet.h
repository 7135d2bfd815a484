#pragma once
// Truncated Taylor arithmetic in time ("jets"): a value together with its first three time
// derivatives, carried through +, -, *, /, sqrt, sin, cos and atan2 exactly. The site scenarios
// write each trajectory once as a function of a jet t = (t0, 1, 0, 0) and read velocity,
// acceleration and the attitude's derivative off the result, so the IMU the simulator derives
// (specific force from the acceleration, angular rate from dR/dt) is consistent with the truth by
// construction, without a hand-derived derivative per vehicle model and without finite
// differences. Coefficient k of every result depends only on coefficients 0..k of the inputs, so
// a coefficient that was lost (the top one after dt()) is NaN and stays confined to that order.
#include <array>
#include <cmath>
#include <limits>

namespace uwbfuse::fusion::sim {

class Jet {
 public:
  static constexpr int kOrder = 3;  // highest derivative carried
  static constexpr int kSize = kOrder + 1;

  Jet() = default;
  Jet(double value) { c_[0] = value; }  // NOLINT: a constant converts implicitly
  static Jet variable(double t) {
    Jet j(t);
    j.c_[1] = 1.0;
    return j;
  }

  double value() const { return c_[0]; }
  // The k-th time derivative (k = 0..kOrder): k! times the k-th Taylor coefficient.
  double d(int k) const {
    static constexpr std::array<double, kSize> fact{1.0, 1.0, 2.0, 6.0};
    return c_[k] * fact[k];
  }
  double coeff(int k) const { return c_[k]; }

  // d/dt: one order is lost (the new top coefficient is unknown: NaN).
  Jet dt() const {
    Jet r;
    for (int k = 0; k < kOrder; ++k) r.c_[k] = (k + 1) * c_[k + 1];
    r.c_[kOrder] = std::numeric_limits<double>::quiet_NaN();
    return r;
  }

  Jet operator-() const {
    Jet r;
    for (int k = 0; k < kSize; ++k) r.c_[k] = -c_[k];
    return r;
  }
  Jet& operator+=(const Jet& o) {
    for (int k = 0; k < kSize; ++k) c_[k] += o.c_[k];
    return *this;
  }
  Jet& operator-=(const Jet& o) {
    for (int k = 0; k < kSize; ++k) c_[k] -= o.c_[k];
    return *this;
  }
  Jet& operator*=(double s) {
    for (int k = 0; k < kSize; ++k) c_[k] *= s;
    return *this;
  }
  friend Jet operator+(Jet a, const Jet& b) { return a += b; }
  friend Jet operator-(Jet a, const Jet& b) { return a -= b; }
  friend Jet operator*(Jet a, double s) { return a *= s; }
  friend Jet operator*(double s, Jet a) { return a *= s; }
  friend Jet operator/(Jet a, double s) { return a *= 1.0 / s; }

  // Cauchy product of the series, truncated.
  friend Jet operator*(const Jet& a, const Jet& b) {
    Jet r;
    for (int k = 0; k < kSize; ++k) {
      double s = 0.0;
      for (int j = 0; j <= k; ++j) s += a.c_[j] * b.c_[k - j];
      r.c_[k] = s;
    }
    return r;
  }
  // w = a / b from w * b = a, solved order by order.
  friend Jet operator/(const Jet& a, const Jet& b) {
    Jet w;
    for (int k = 0; k < kSize; ++k) {
      double s = a.c_[k];
      for (int j = 1; j <= k; ++j) s -= b.c_[j] * w.c_[k - j];
      w.c_[k] = s / b.c_[0];
    }
    return w;
  }
  friend Jet sqrt(const Jet& a) {  // w * w = a; needs a.value() > 0
    Jet w;
    w.c_[0] = std::sqrt(a.c_[0]);
    for (int k = 1; k < kSize; ++k) {
      double s = a.c_[k];
      for (int j = 1; j < k; ++j) s -= w.c_[j] * w.c_[k - j];
      w.c_[k] = s / (2.0 * w.c_[0]);
    }
    return w;
  }
  // sin and cos together from s' = c u', c' = -s u' (k s_k = sum_j j u_j c_{k-j}).
  friend void sincos(const Jet& u, Jet& s, Jet& c) {
    s = Jet();
    c = Jet();
    s.c_[0] = std::sin(u.c_[0]);
    c.c_[0] = std::cos(u.c_[0]);
    for (int k = 1; k < kSize; ++k) {
      double ss = 0.0, cc = 0.0;
      for (int j = 1; j <= k; ++j) {
        ss += j * u.c_[j] * c.c_[k - j];
        cc -= j * u.c_[j] * s.c_[k - j];
      }
      s.c_[k] = ss / k;
      c.c_[k] = cc / k;
    }
  }
  friend Jet sin(const Jet& u) {
    Jet s, c;
    sincos(u, s, c);
    return s;
  }
  friend Jet cos(const Jet& u) {
    Jet s, c;
    sincos(u, s, c);
    return c;
  }
  // The angle of (x, y): value from std::atan2, higher orders by integrating
  // theta' = (x y' - y x') / (x^2 + y^2). Needs (x, y) != 0.
  friend Jet atan2(const Jet& y, const Jet& x) {
    const Jet rate = (x * y.dt() - y * x.dt()) / (x * x + y * y);
    Jet r;
    r.c_[0] = std::atan2(y.c_[0], x.c_[0]);
    for (int k = 1; k < kSize; ++k) r.c_[k] = rate.c_[k - 1] / k;
    return r;
  }

 private:
  std::array<double, kSize> c_{};
};

// Polynomial sum_k a[k] x^k by Horner's rule (coefficients in increasing order).
template <std::size_t N>
Jet polynomial(const std::array<double, N>& a, const Jet& x) {
  Jet r(a[N - 1]);
  for (std::size_t k = N - 1; k-- > 0;) r = r * x + Jet(a[k]);
  return r;
}

}  // namespace uwbfuse::fusion::sim
