#include "fusion/calibration/multi_position.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace uwbfuse::fusion::calibration {
namespace {

std::string format(const char* fmt, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

int samples_within(const TriadSeries& s, double seconds) {
  const double t_end = s.front().t + seconds;
  const auto it = std::upper_bound(s.begin(), s.end(), t_end,
                                   [](double t, const TriadSample& x) { return t < x.t; });
  return static_cast<int>(it - s.begin());
}

int first_at_or_after(const TriadSeries& s, double t) {
  const auto it = std::lower_bound(s.begin(), s.end(), t, [](const TriadSample& x, double v) { return x.t < v; });
  return static_cast<int>(it - s.begin());
}

}  // namespace

std::vector<GyroMotion> gyro_motions(const TriadSeries& acc, const TriadSeries& gyro,
                                     const std::vector<StaticInterval>& intervals, const TriadCalibration& acc_calib) {
  std::vector<GyroMotion> out;
  for (std::size_t i = 0; i + 1 < intervals.size(); ++i) {
    GyroMotion m;
    m.first = first_at_or_after(gyro, intervals[i].t_end);
    m.last = first_at_or_after(gyro, intervals[i + 1].t_start) - 1;
    if (m.first >= static_cast<int>(gyro.size()) || m.last <= m.first) continue;
    m.u_from = acc_calib.apply(series_mean(acc, intervals[i].start, intervals[i].end)).normalized();
    m.u_to = acc_calib.apply(series_mean(acc, intervals[i + 1].start, intervals[i + 1].end)).normalized();
    out.push_back(m);
  }
  return out;
}

MultiPositionResult calibrate_multi_position(const TriadSeries& acc, const TriadSeries& gyro,
                                             const MultiPositionConfig& cfg, const ProgressFn& progress,
                                             const StageFn& stage) {
  auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };
  // Steps: one per k, then the gyroscope (its LM fit costs about as much as one k's).
  const double steps = static_cast<double>(cfg.k_max - cfg.k_min + 2);
  auto enter = [&](const std::string& name, int step) {
    if (stage) stage(name, static_cast<double>(step) / steps);
  };
  if (!(cfg.g > 0.0)) throw CalibrationError("gravity magnitude must be positive (m/s^2)");
  if (cfg.k_min < 1 || cfg.k_max < cfg.k_min) throw CalibrationError("threshold multipliers need 1 <= k_min <= k_max");
  if (acc.size() < 2 || gyro.size() < 2) throw CalibrationError("need at least 2 accelerometer and 2 gyroscope samples");
  if (static_cast<int>(acc.size()) <= cfg.window)
    throw CalibrationError(format("only %zu accelerometer samples: need more than the %d-sample detector window",
                                  acc.size(), cfg.window));

  for (const TriadSeries* s : {&acc, &gyro})
    for (std::size_t i = 0; i < s->size(); ++i) {
      const auto& x = (*s)[i];
      if (!std::isfinite(x.t) || !x.v.allFinite())
        throw CalibrationError(format("%s sample %zu is not finite", s == &acc ? "accelerometer" : "gyroscope", i));
      if (i > 0 && !(x.t > (*s)[i - 1].t))
        throw CalibrationError(format("%s sample %zu: time %.9g s does not increase", s == &acc ? "accelerometer" : "gyroscope",
                                      i, x.t));
    }

  MultiPositionResult res;
  res.init_samples_acc = samples_within(acc, cfg.init_static_s);
  res.init_samples_gyro = samples_within(gyro, cfg.init_static_s);
  if (res.init_samples_acc < 2 || res.init_samples_gyro < 2)
    throw CalibrationError(format("the initial static interval (%.3g s) holds fewer than 2 samples", cfg.init_static_s));
  res.init_acc_variance = series_variance(acc, 0, res.init_samples_acc - 1);
  const double base = res.init_acc_variance.norm();
  say(format("initial static interval: %.2f s, %d accelerometer samples, |variance| %.4g raw^2",
             cfg.init_static_s, res.init_samples_acc, base));
  if (!(base > 0.0))
    throw CalibrationError("the accelerometer does not vary at all in the initial static interval: "
                           "the detector threshold (a multiple of that variance) would be zero");

  // Accelerometer: one fit per threshold multiplier.
  double best_score = INFINITY;
  for (int k = cfg.k_min; k <= cfg.k_max; ++k) {
    enter("accelerometer fit, k = " + std::to_string(k) + " of " + std::to_string(cfg.k_min) + ".." +
              std::to_string(cfg.k_max),
          k - cfg.k_min);
    KCandidate c;
    c.k = k;
    c.threshold = k * base;
    const auto all = detect_static_intervals(acc, c.threshold, cfg.window);
    const auto used = long_intervals(all, cfg.min_interval_samples);
    c.intervals_detected = static_cast<int>(all.size());
    c.intervals_used = static_cast<int>(used.size());
    if (c.intervals_used < cfg.min_intervals) {
      say(format("k = %d: %d static intervals (%d of >= %d samples): fewer than %d, skipped", k,
                 c.intervals_detected, c.intervals_used, cfg.min_interval_samples, cfg.min_intervals));
      res.candidates.push_back(c);
      continue;
    }
    std::vector<Vec3> means, samples;
    for (const auto& iv : used) {
      means.push_back(series_mean(acc, iv.start, iv.end));
      if (!cfg.acc_use_means)
        for (int j = iv.start; j < iv.start + cfg.min_interval_samples; ++j) samples.push_back(acc[static_cast<std::size_t>(j)].v);
    }
    if (cfg.acc_use_means) samples = means;
    const auto guess = acc_initial_guess(means, cfg.g);
    if (!guess) {
      say(format("k = %d: the static means do not differ: skipped", k));
      res.candidates.push_back(c);
      continue;
    }
    const AccFit fit = fit_accelerometer(samples, cfg.g, guess->calib, cfg.lm);
    c.fitted = true;
    c.ellipsoid_start = guess->from_ellipsoid;
    c.initial_cost = fit.lm.initial_cost;
    c.cost = fit.lm.final_cost;
    c.rms = fit.rms;
    c.iterations = fit.lm.iterations;
    c.converged = fit.lm.converged();
    say(format("k = %d: %d static intervals (%d used, %d residuals), start from %s: cost %.6g -> %.6g (m/s^2)^2, "
               "RMS %.5f m/s^2, %d iterations (%s)",
               k, c.intervals_detected, c.intervals_used, fit.residuals,
               guess->from_ellipsoid ? "ellipsoid fit" : "bounding box", c.initial_cost, c.cost, c.rms, c.iterations,
               to_string(fit.lm.stop)));
    res.candidates.push_back(c);
    const double score = cfg.selection == KSelection::MinRms ? c.rms : c.cost;
    if (c.converged && score < best_score) {
      best_score = score;
      res.chosen_k = k;
      res.threshold = c.threshold;
      res.intervals = used;
      res.acc = fit;
      res.acc_initial = guess->calib;
      res.acc_initial_from_ellipsoid = guess->from_ellipsoid;
    }
  }
  if (res.chosen_k == 0)
    throw CalibrationError(format("no threshold multiplier k in %d..%d gave %d static intervals of >= %d samples "
                                  "with a converged fit: hold the unit still longer in each position, use more "
                                  "positions, or check --init-static",
                                  cfg.k_min, cfg.k_max, cfg.min_intervals, cfg.min_interval_samples));
  res.calib.acc = res.acc.calib;
  say(format("accelerometer: chose k = %d (%zu intervals), RMS %.5f m/s^2", res.chosen_k, res.intervals.size(),
             res.acc.rms));

  // Gyroscope.
  enter("gyroscope fit", cfg.k_max - cfg.k_min + 1);
  const Vec3 bias = series_mean(gyro, 0, res.init_samples_gyro - 1);
  TriadSeries unbiased = gyro;
  for (auto& s : unbiased) s.v -= bias;
  const auto motions = gyro_motions(acc, unbiased, res.intervals, res.calib.acc);
  if (motions.size() < 3)
    throw CalibrationError(format("only %zu rotations between static intervals overlap the gyroscope data: need >= 3",
                                  motions.size()));
  const double s0 = gyro_initial_scale(unbiased, motions);
  res.gyro_initial.K = s0 * Mat3::Identity();
  res.gyro_initial.B = bias;
  say(format("gyroscope: bias from the initial interval (%d samples), %zu rotations, starting scale %.6g "
             "(SI per raw unit, 1/%.6g)",
             res.init_samples_gyro, motions.size(), s0, 1.0 / s0));
  res.gyro = fit_gyroscope(unbiased, motions, bias, res.gyro_initial, cfg.lm);
  res.calib.gyro = res.gyro.calib;
  enter("done", cfg.k_max - cfg.k_min + 2);
  say(format("gyroscope: cost %.6g -> %.6g (unit-vector chord^2), RMS angle %.4f deg, max %.4f deg, "
             "%d iterations (%s)",
             res.gyro.lm.initial_cost, res.gyro.lm.final_cost, res.gyro.rms_angle * 180.0 / M_PI,
             res.gyro.max_angle * 180.0 / M_PI, res.gyro.lm.iterations, to_string(res.gyro.lm.stop)));
  return res;
}

}  // namespace uwbfuse::fusion::calibration
