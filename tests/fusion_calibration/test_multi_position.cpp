// End-to-end calibration of simulated recordings with known T, K, B: the parameters are
// recovered from data alone (no initial guesses given), within tolerances far below the
// misalignments and scale errors that were put in.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "fusion/calibration/multi_position.h"
#include "multi_position_sim.h"

namespace cal = uwbfuse::fusion::calibration;
namespace sim = uwbfuse::test::calib;
using uwbfuse::fusion::Mat3;
using uwbfuse::fusion::Vec3;

namespace {

void check_recovered(const cal::TriadCalibration& est, const cal::TriadCalibration& truth, const char* name,
                     double mis_tol, double scale_tol, double bias_tol_si) {
  INFO(name << " T est\n" << est.T << "\ntruth\n" << truth.T);
  INFO(name << " K est " << est.K.diagonal().transpose() << " truth " << truth.K.diagonal().transpose());
  INFO(name << " B est " << est.B.transpose() << " truth " << truth.B.transpose());
  CHECK((est.T - truth.T).cwiseAbs().maxCoeff() < mis_tol);
  CHECK((est.K.diagonal().cwiseQuotient(truth.K.diagonal()) - Vec3::Ones()).cwiseAbs().maxCoeff() < scale_tol);
  // Bias error expressed in SI units through the true scale (a count means nothing by itself).
  CHECK((truth.K * (est.B - truth.B)).cwiseAbs().maxCoeff() < bias_tol_si);
}

}  // namespace

TEST_CASE("synthetic Xsens-like recording: T, K, B of both triads recovered", "[calibration][synthetic]") {
  const auto truth = sim::xsens_like_truth();
  sim::SimConfig cfg;  // 30 positions, 3 counts of noise (~0.007 m/s^2, ~5e-4 rad/s)
  const auto rec = sim::simulate(cfg, truth);
  cal::MultiPositionConfig mp;
  mp.g = cfg.g;
  mp.init_static_s = cfg.init_static_s;
  const auto res = cal::calibrate_multi_position(rec.acc, rec.gyro, mp);

  CHECK(res.intervals.size() == rec.static_windows.size());
  CHECK(res.acc_initial_from_ellipsoid);
  // Tolerances: misalignment 5e-4 rad, scale 5e-4 relative, accelerometer bias 2e-3 m/s^2 (the
  // truth has misalignments up to 1.2e-2 rad and scales 2 % apart; the errors measured over seeds
  // 1, 2, 3, 7 were <= 9e-5 rad, <= 8.5e-5 and <= 3.9e-4 m/s^2 and shrink tenfold with tenfold
  // less noise, i.e. they are noise, not bias of the method).
  check_recovered(res.calib.acc, truth.acc, "acc", 5e-4, 5e-4, 2e-3);
  // Gyro bias: the mean of 5000 samples of 3-count noise, expected error 0.04 count = 7e-6 rad/s.
  check_recovered(res.calib.gyro, truth.gyro, "gyro", 5e-4, 5e-4, 5e-5);
  // The residuals are at the noise level: per-sample |a| error ~ sigma * |K| = 0.0072 m/s^2.
  CHECK(res.acc.rms == Approx(cfg.acc_noise / 415.0).epsilon(0.15));
  CHECK(res.gyro.rms_angle < 1e-3);  // rad
  CHECK(res.acc.lm.converged());
  CHECK(res.gyro.lm.converged());
  // The data-derived starting points are close but not the answer: the LM did the real work.
  CHECK((res.acc_initial.T - truth.acc.T).cwiseAbs().maxCoeff() >
        10.0 * (res.calib.acc.T - truth.acc.T).cwiseAbs().maxCoeff());
  CHECK(res.acc.lm.initial_cost > 2.0 * res.acc.lm.final_cost);
  CHECK(res.gyro.lm.initial_cost > 100.0 * res.gyro.lm.final_cost);
  // The isotropic scan lands within 2 % of the mean true gyro scale.
  CHECK(res.gyro_initial.K(0, 0) == Approx(truth.gyro.K.trace() / 3.0).epsilon(0.02));
}

TEST_CASE("calibration reports its stages in order with a share that never goes back", "[calibration][synthetic]") {
  const auto truth = sim::xsens_like_truth();
  sim::SimConfig cfg;
  cfg.positions = 12;
  const auto rec = sim::simulate(cfg, truth);
  cal::MultiPositionConfig mp;
  mp.g = cfg.g;
  mp.init_static_s = cfg.init_static_s;
  std::vector<std::pair<std::string, double>> seen;
  cal::calibrate_multi_position(rec.acc, rec.gyro, mp, {},
                                [&](const std::string& stage, double fraction) { seen.emplace_back(stage, fraction); });
  const int ks = mp.k_max - mp.k_min + 1;
  REQUIRE(seen.size() == static_cast<std::size_t>(ks + 2));  // one per k, the gyroscope fit, done
  for (int i = 0; i < ks; ++i)
    CHECK(seen[i].first.find("accelerometer fit, k = " + std::to_string(mp.k_min + i)) == 0);
  CHECK(seen[ks].first == "gyroscope fit");
  CHECK(seen[ks + 1].first == "done");
  CHECK(seen.front().second == 0.0);
  for (std::size_t i = 1; i < seen.size(); ++i) CHECK(seen[i].second > seen[i - 1].second);
  CHECK(seen.back().second <= 1.0);
}

TEST_CASE("calibrated samples of a new recording read gravity and the true rates", "[calibration][synthetic]") {
  const auto truth = sim::xsens_like_truth();
  sim::SimConfig cfg;
  cfg.seed = 11;
  cfg.acc_noise = 0.0;
  cfg.gyro_noise = 0.0;
  cfg.round_to_counts = false;
  cfg.positions = 4;
  const auto rec = sim::simulate(cfg, truth);
  // apply() is the exact inverse of the simulator's raw model: a still sample reads (0, 0, g).
  const uwbfuse::fusion::ImuSample raw{rec.acc[10].t, rec.acc[10].v, rec.gyro[10].v};
  const auto si = truth.apply(raw);
  CHECK((si.acc - Vec3(0, 0, cfg.g)).norm() < 1e-9);
  CHECK(si.gyro.norm() < 1e-12);
  CHECK(si.t == raw.t);
}

TEST_CASE("calibration refuses input it cannot use, with a reason", "[calibration][errors]") {
  const auto truth = sim::xsens_like_truth();
  sim::SimConfig cfg;
  cfg.positions = 5;  // fewer than the 12 intervals the fit requires
  const auto rec = sim::simulate(cfg, truth);
  cal::MultiPositionConfig mp;
  CHECK_THROWS_WITH(cal::calibrate_multi_position(rec.acc, rec.gyro, mp), Catch::Contains("static intervals"));

  cal::TriadSeries flat;
  for (int i = 0; i < 1000; ++i) flat.push_back({0.01 * i, Vec3(1, 2, 3)});
  CHECK_THROWS_WITH(cal::calibrate_multi_position(flat, flat, mp), Catch::Contains("does not vary"));
  const cal::TriadSeries short_series(flat.begin(), flat.begin() + 20);
  CHECK_THROWS_AS(cal::calibrate_multi_position(short_series, short_series, mp), cal::CalibrationError);
  auto backwards = rec.acc;
  backwards[500].t = backwards[499].t;
  CHECK_THROWS_WITH(cal::calibrate_multi_position(backwards, rec.gyro, mp), Catch::Contains("sample 500"));
  auto nan = rec.gyro;
  nan[42].v(1) = std::nan("");
  CHECK_THROWS_WITH(cal::calibrate_multi_position(rec.acc, nan, mp), Catch::Contains("gyroscope sample 42 is not finite"));
}
