#pragma once
// A vehicle's motion as a function of time: the IMU's position and attitude as jets (jet.h), and
// the kinematics read off them. Every site scenario's vehicle model implements Motion; the IMU,
// the truth and the ranges are all derived from the same Kinematics, so they cannot disagree.
// Frames: world = the anchors' frame (right-handed, z up, metres); body = the IMU's (right-handed,
// x forward, z up when level). R maps body to world.
#include <array>

#include "fusion/sim/jet.h"
#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::sim {

using JVec3 = std::array<Jet, 3>;
using JMat3 = std::array<std::array<Jet, 3>, 3>;  // [row][col]

inline JVec3 operator+(const JVec3& a, const JVec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline JVec3 operator-(const JVec3& a, const JVec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline JVec3 operator*(const Jet& s, const JVec3& a) { return {s * a[0], s * a[1], s * a[2]}; }
inline Jet dot(const JVec3& a, const JVec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline JVec3 cross(const JVec3& a, const JVec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline JVec3 normalized(const JVec3& a) {
  const Jet inv = Jet(1.0) / sqrt(dot(a, a));
  return inv * a;
}
inline JVec3 jvec(const Vec3& v) { return {Jet(v.x()), Jet(v.y()), Jet(v.z())}; }
inline JVec3 dt(const JVec3& a) { return {a[0].dt(), a[1].dt(), a[2].dt()}; }

inline JMat3 operator*(const JMat3& a, const JMat3& b) {
  JMat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
  return r;
}
inline JMat3 operator*(const JMat3& a, const Mat3& b) {
  JMat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i][j] = a[i][0] * b(0, j) + a[i][1] * b(1, j) + a[i][2] * b(2, j);
  return r;
}
inline JMat3 from_columns(const JVec3& x, const JVec3& y, const JVec3& z) {
  JMat3 r;
  for (int i = 0; i < 3; ++i) {
    r[i][0] = x[i];
    r[i][1] = y[i];
    r[i][2] = z[i];
  }
  return r;
}
// Elementary rotations (active, right-handed) by a jet angle.
inline JMat3 rot_z(const Jet& a) {
  Jet s, c;
  sincos(a, s, c);
  return {{{c, -s, Jet(0.0)}, {s, c, Jet(0.0)}, {Jet(0.0), Jet(0.0), Jet(1.0)}}};
}
inline JMat3 rot_y(const Jet& a) {
  Jet s, c;
  sincos(a, s, c);
  return {{{c, Jet(0.0), s}, {Jet(0.0), Jet(1.0), Jet(0.0)}, {-s, Jet(0.0), c}}};
}
inline JMat3 rot_x(const Jet& a) {
  Jet s, c;
  sincos(a, s, c);
  return {{{Jet(1.0), Jet(0.0), Jet(0.0)}, {Jet(0.0), c, -s}, {Jet(0.0), s, c}}};
}

// The IMU's pose as jets: p (world, m) and R (body -> world).
struct JetPose {
  JVec3 p;
  JMat3 R;
};

// What the IMU and the truth are made of, at one instant.
struct Kinematics {
  Vec3 p = Vec3::Zero();        // IMU position, m
  Vec3 v = Vec3::Zero();        // m/s
  Vec3 a = Vec3::Zero();        // m/s^2 (kinematic, without gravity)
  Mat3 R = Mat3::Identity();    // body -> world
  Mat3 R_dot = Mat3::Zero();    // dR/dt, 1/s
  Vec3 omega_b = Vec3::Zero();  // body angular rate, rad/s: vee(R^T dR/dt)
};

inline Kinematics kinematics(const JetPose& pose) {
  Kinematics k;
  for (int i = 0; i < 3; ++i) {
    k.p[i] = pose.p[i].d(0);
    k.v[i] = pose.p[i].d(1);
    k.a[i] = pose.p[i].d(2);
    for (int j = 0; j < 3; ++j) {
      k.R(i, j) = pose.R[i][j].d(0);
      k.R_dot(i, j) = pose.R[i][j].d(1);
    }
  }
  // R^T dR/dt is skew-symmetric for a rotation; average its two halves against rounding.
  const Mat3 W = k.R.transpose() * k.R_dot;
  k.omega_b = 0.5 * Vec3(W(2, 1) - W(1, 2), W(0, 2) - W(2, 0), W(1, 0) - W(0, 1));
  return k;
}

class Motion {
 public:
  virtual ~Motion() = default;
  // The IMU's pose at time t (a jet in t: pass Jet::variable(t)), s since the start.
  virtual JetPose pose(const Jet& t) const = 0;
  // Relative rotor speed for the motor-vibration model (1 = hover, 0 = motors off); only
  // multirotors have rotors.
  virtual double rotor_speed(double /*t*/) const { return 0.0; }

  Kinematics at(double t) const { return kinematics(pose(Jet::variable(t))); }
};

}  // namespace uwbfuse::fusion::sim
