// Unit conversions of the IEEE 952 terms, the paper's Allan table in SI, and the filter noise model (fusion/state/imu_noise.h).
#include <catch2/catch.hpp>

#include <cmath>

#include "fusion/allan/noise_model.h"
#include "fusion/allan/noise_terms.h"

using namespace uwbfuse::fusion::allan;
using Catch::Matchers::WithinRel;
using uwbfuse::fusion::Vec3;

namespace {
const double kPi = 3.14159265358979323846;
}

TEST_CASE("paper units to SI, checked by hand-written arithmetic", "[allan][units]") {
  // 2.21 deg/sqrt(h): 2.21 deg x (pi/180 rad/deg) / sqrt(3600 s) = 2.21 pi / 180 / 60 rad/sqrt(s).
  CHECK_THAT(kPaperGyroAllan[0].angle_random_walk, WithinRel(2.21 * kPi / 180 / 60, 1e-14));
  CHECK_THAT(kPaperGyroAllan[0].angle_random_walk, WithinRel(6.4286e-4, 1e-4));
  // 7.51e-3 deg -> rad.
  CHECK_THAT(kPaperGyroAllan[0].quantization, WithinRel(7.51e-3 * kPi / 180, 1e-14));
  // 55.4 deg/h -> rad/s.
  CHECK_THAT(kPaperGyroAllan[0].bias_instability, WithinRel(55.4 * kPi / 180 / 3600, 1e-14));
  // 148 deg/h/sqrt(h) -> rad/s / sqrt(s): / 3600 s / sqrt(3600 s).
  CHECK_THAT(kPaperGyroAllan[0].rate_random_walk, WithinRel(148 * kPi / 180 / 3600 / 60, 1e-14));
  // 329 deg/h^2 -> rad/s^2.
  CHECK_THAT(kPaperGyroAllan[0].rate_ramp, WithinRel(329 * kPi / 180 / 3600 / 3600, 1e-14));
  CHECK_THAT(kPaperGyroAllan[1].angle_random_walk, WithinRel(0.908 * kPi / 180 / 60, 1e-14));
  CHECK_THAT(kPaperGyroAllan[2].rate_random_walk, WithinRel(0.438 * kPi / 180 / 216000, 1e-14));
  CHECK(kPaperGyroAllan[1].rate_ramp == 0.0);
  // The filter's own conversion (fusion/state/imu_noise.h) (another implementation) agrees.
  CHECK_THAT(kPaperGyroAllan[2].angle_random_walk, WithinRel(uwbfuse::fusion::state::arw_to_density(0.989), 1e-12));
  CHECK_THAT(kPaperGyroAllan[1].rate_random_walk, WithinRel(uwbfuse::fusion::state::rrw_to_density(0.681), 1e-12));
}

TEST_CASE("SI to paper units and back", "[allan][units]") {
  const AllanTerms si{1e-4, 2e-4, 3e-5, 4e-6, 5e-7};
  const PaperAllanTerms p = to_paper_units(si);
  CHECK_THAT(p.angle_random_walk, WithinRel(2e-4 * 180 / kPi * 60, 1e-14));
  CHECK_THAT(p.rate_ramp, WithinRel(5e-7 * 180 / kPi * 3600 * 3600, 1e-14));
  const AllanTerms back = from_paper_units(p);
  CHECK_THAT(back.quantization, WithinRel(si.quantization, 1e-14));
  CHECK_THAT(back.bias_instability, WithinRel(si.bias_instability, 1e-14));
  CHECK_THAT(back.rate_random_walk, WithinRel(si.rate_random_walk, 1e-14));
  CHECK(std::isnan(to_paper_units(AllanTerms{}).angle_random_walk));
}

TEST_CASE("noise model from fitted terms and its discrete forms", "[allan][noise]") {
  const ImuNoise n = noise_from_gyro_terms(kPaperGyroAllan);
  CHECK(n.gyro_white[0] == kPaperGyroAllan[0].angle_random_walk);
  CHECK(n.gyro_bias_rw[2] == kPaperGyroAllan[2].rate_random_walk);
  CHECK(std::isnan(n.accel_white[0]));
  // PSD N^2; a 0.01 s step adds N^2 x 0.01 to the angle variance; one 100 Hz sample has N^2 / 0.01.
  const double N = 1e-3;
  CHECK_THAT(spectral_density(N), WithinRel(1e-6, 1e-14));
  CHECK_THAT(random_walk_variance(N, 0.01), WithinRel(1e-8, 1e-14));
  CHECK_THAT(white_sample_variance(N, 0.01), WithinRel(1e-4, 1e-14));
  // Summed over 1 s the angle variance is N^2 x 1 s whatever the step: the walk is consistent.
  CHECK_THAT(100 * random_walk_variance(N, 0.01), WithinRel(random_walk_variance(N, 1.0), 1e-12));

  ImuNoise partial;
  partial.gyro_white = Vec3(1e-4, kNaN, 3e-4);
  uwbfuse::fusion::state::ImuNoiseDensities base;
  base.gyro_white = Vec3::Constant(9.0);
  base.accel_white = base.gyro_bias_rw = base.accel_bias_rw = Vec3::Constant(8.0);
  const auto merged = merged_into(partial, base);
  CHECK(merged.gyro_white[0] == 1e-4);
  CHECK(merged.gyro_white[1] == 9.0);  // absent: kept from the base
  CHECK(merged.gyro_white[2] == 3e-4);
  CHECK(merged.accel_bias_rw[0] == 8.0);
}
