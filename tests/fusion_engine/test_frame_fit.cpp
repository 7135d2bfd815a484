// The rigid 2D fit of a survey's layout onto the configured one (fusion/survey/frame_fit.h):
// configured points made from surveyed ones by a known rotation, translation and reflection must
// give that transform back; noise gives the rms it was made with; no scale is ever fitted.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "fusion/sim/random.h"
#include "fusion/survey/frame_fit.h"

using namespace uwbfuse::fusion;
using survey::fit_rigid_2d;

namespace {

const std::vector<Vec3> kSurveyed = {{0, 0, 2.4}, {8.0, 0, 2.5}, {7.5, 6.0, 2.4}, {-0.5, 6.2, 2.6}, {4.0, 3.1, 2.9}};

// The truth transform, written out independently of the fit: reflect y, then rotate, then shift.
Vec3 transform(const Vec3& p, double angle, bool reflect, double tx, double ty) {
  const double y = reflect ? -p.y() : p.y();
  return {std::cos(angle) * p.x() - std::sin(angle) * y + tx, std::sin(angle) * p.x() + std::cos(angle) * y + ty, p.z()};
}

}  // namespace

TEST_CASE("a known rotation and translation come back exactly", "[survey][frame]") {
  const double angle = 0.7, tx = 12.3, ty = -4.5;
  std::vector<Vec3> configured;
  for (const auto& p : kSurveyed) configured.push_back(transform(p, angle, false, tx, ty));
  const auto f = fit_rigid_2d(kSurveyed, configured);
  REQUIRE(f.ok);
  CHECK_FALSE(f.reflected);
  CHECK(f.rotation_rad == Approx(angle).margin(1e-9));
  CHECK(f.translation.x() == Approx(tx).margin(1e-9));
  CHECK(f.translation.y() == Approx(ty).margin(1e-9));
  CHECK(f.rms_m < 1e-9);
  CHECK(f.points == 5);
  for (std::size_t k = 0; k < kSurveyed.size(); ++k) {
    CHECK((f.apply(kSurveyed[k]) - configured[k]).norm() < 1e-9);
    CHECK(f.apply(kSurveyed[k]).z() == kSurveyed[k].z());  // heights untouched
  }
}

TEST_CASE("a reflected layout is fitted with the reflection", "[survey][frame]") {
  const double angle = -2.1, tx = -3.0, ty = 7.0;
  std::vector<Vec3> configured;
  for (const auto& p : kSurveyed) configured.push_back(transform(p, angle, true, tx, ty));
  const auto f = fit_rigid_2d(kSurveyed, configured);
  REQUIRE(f.ok);
  CHECK(f.reflected);
  CHECK(std::remainder(f.rotation_rad - angle, 2 * M_PI) == Approx(0).margin(1e-9));
  CHECK(f.rms_m < 1e-9);
  for (std::size_t k = 0; k < kSurveyed.size(); ++k) CHECK((f.apply(kSurveyed[k]) - configured[k]).norm() < 1e-9);
  // A sigma keeps its horizontal length through the rotation.
  const auto sigma = f.apply_sigma({0.01, 0.02, 0.03});
  CHECK(std::hypot(sigma.x(), sigma.y()) == Approx(std::hypot(0.01, 0.02)));
  CHECK(sigma.z() == 0.03);
}

TEST_CASE("noisy configured positions: the rms is the noise's, no scale is fitted", "[survey][frame]") {
  sim::Rng rng(7);
  const double angle = 1.2;
  std::vector<Vec3> configured;
  double noise_sq = 0;
  for (const auto& p : kSurveyed) {
    Vec3 q = transform(p, angle, false, 1.0, 2.0);
    const Vec3 e(0.02 * rng.normal(), 0.02 * rng.normal(), 0);
    noise_sq += e.squaredNorm();
    configured.push_back(q + e);
  }
  const auto f = fit_rigid_2d(kSurveyed, configured);
  REQUIRE(f.ok);
  CHECK(f.rotation_rad == Approx(angle).margin(0.01));
  // Least squares fits three of the ten degrees of freedom: the rms is below the noise's own.
  CHECK(f.rms_m <= std::sqrt(noise_sq / 5) + 1e-12);
  CHECK(f.rms_m > 0.2 * std::sqrt(noise_sq / 5));
  // Scaled by 10 %: a rigid fit cannot absorb it, the rms says so.
  std::vector<Vec3> scaled;
  for (const auto& p : kSurveyed) scaled.push_back(transform(p * 1.1, angle, false, 0, 0));
  CHECK(fit_rigid_2d(kSurveyed, scaled).rms_m > 0.2);
}

TEST_CASE("two points fit without a reflection; one point or no spread is no fit", "[survey][frame]") {
  const std::vector<Vec3> two = {{0, 0, 0}, {5, 0, 0}};
  const std::vector<Vec3> to = {{1, 1, 0}, {1, 6, 0}};
  const auto f = fit_rigid_2d(two, to);
  REQUIRE(f.ok);
  CHECK_FALSE(f.reflected);
  CHECK(f.rotation_rad == Approx(M_PI / 2));
  CHECK(f.rms_m < 1e-9);
  CHECK_FALSE(fit_rigid_2d({{1, 1, 0}}, {{2, 2, 0}}).ok);
  CHECK_FALSE(fit_rigid_2d({{1, 1, 0}, {1, 1, 0}}, {{2, 2, 0}, {3, 3, 0}}).ok);
  CHECK_FALSE(fit_rigid_2d(two, {{0, 0, 0}}).ok);
}
