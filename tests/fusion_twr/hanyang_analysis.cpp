#include "tests/fusion_twr/hanyang_analysis.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "drivers/parsers/dw1000_rx_power.h"
#include "fusion/twr/time_of_flight.h"

namespace uwbfuse::tests::twr {
namespace ft = fusion::twr;

namespace {

ft::SsTwrIntervals intervals_from_raw(const HanyangRow& r) {
  return ft::ss_twr_intervals({r.poll_tx, r.poll_rx, r.resp_tx, r.resp_rx}, ft::TimestampWidth::Bits32);
}

}  // namespace

bool used_for_fit(const HanyangFile& f) {
  return f.los && std::fmod(f.horizontal_m, 4.0) == 0.0;
}

DatasetAnalysis analyse(const std::vector<HanyangFile>& files) {
  DatasetAnalysis a;
  std::vector<double> fit_comp, fit_fw, fit_truth;
  for (const auto& f : files) {
    if (!used_for_fit(f)) continue;
    for (const auto& r : f.rows) {
      fit_comp.push_back(ft::ss_twr_distance_m(intervals_from_raw(r)));
      fit_fw.push_back(r.distance_fw_m);
      fit_truth.push_back(f.truth_m);
    }
  }
  if (fit_truth.empty()) throw std::runtime_error("analyse: no LOS file to fit the calibration on");
  a.cal_comp = ft::fit_linear_calibration(fit_comp, fit_truth);
  a.cal_fw = ft::fit_linear_calibration(fit_fw, fit_truth);
  a.antenna_delay_ticks = ft::fit_antenna_delay_ticks(fit_fw, fit_truth);
  a.fit_rows = fit_truth.size();

  const double metres_per_tick = ft::ticks_to_metres(1.0) / 2.0;  // one tick of round trip
  for (const auto& f : files) {
    FileAnalysis fa;
    fa.file = &f;
    fa.held_out = !used_for_fit(f);
    std::vector<double> c_fw, c_true, fw_true, cc_true, cf_true, ad_true, ppm, ind;
    const auto ad = ft::antenna_delay_calibration(a.antenna_delay_ticks);
    for (const auto& r : f.rows) {
      const auto iv = intervals_from_raw(r);
      if (iv.round_ticks != r.rtd_init || iv.reply_ticks != r.rtd_resp) ++fa.wrap_mismatches;
      const double d = ft::ss_twr_distance_m(iv);
      const double k = (r.distance_fw_m - d) / metres_per_tick;
      const double k_ppm = k / static_cast<double>(iv.reply_ticks) * 1e6;
      if (std::fabs(k - std::round(k)) <= kFirmwareIntegerTolTicks && std::fabs(k_ppm) <= kFirmwareMaxOffsetPpm)
        ++fa.firmware_matches;
      c_fw.push_back(d - r.distance_fw_m);
      c_true.push_back(d - f.truth_m);
      fw_true.push_back(r.distance_fw_m - f.truth_m);
      cc_true.push_back(a.cal_comp.apply(d) - f.truth_m);
      cf_true.push_back(a.cal_fw.apply(r.distance_fw_m) - f.truth_m);
      ad_true.push_back(ad.apply(r.distance_fw_m) - f.truth_m);
      ppm.push_back(k_ppm);
      ind.push_back(r.rssi_dbm - r.rssi_fp_dbm);
    }
    fa.comp_minus_fw = ft::signed_stats(c_fw);
    fa.comp_minus_true = ft::signed_stats(c_true);
    fa.fw_minus_true = ft::signed_stats(fw_true);
    fa.cal_comp_minus_true = ft::signed_stats(cc_true);
    fa.cal_fw_minus_true = ft::signed_stats(cf_true);
    fa.ad_fw_minus_true = ft::signed_stats(ad_true);
    fa.fw_offset_ppm = ft::signed_stats(ppm);
    fa.nlos_indicator_db = ft::signed_stats(ind);
    a.files.push_back(fa);
  }
  return a;
}

namespace {

drivers::dw1000::RxDiagnostics diagnostics(const HanyangRow& r) {
  return {drivers::dw1000::Prf::Mhz64, r.fp_ampl1, r.fp_ampl2, r.fp_ampl3, r.cir_pwr, r.rxpacc};
}

}  // namespace

double first_path_gap_db(const HanyangRow& r, GapSource source) {
  if (source == GapSource::Firmware) return r.rssi_dbm - r.rssi_fp_dbm;
  const auto d = diagnostics(r);
  return drivers::dw1000::rx_power_dbm(d) - drivers::dw1000::first_path_power_dbm(d);
}

std::size_t rows_with_reproduced_rssi(const std::vector<HanyangFile>& files) {
  std::size_t n = 0;
  for (const auto& f : files)
    for (const auto& r : f.rows) n += std::fabs(drivers::dw1000::rx_power_dbm(diagnostics(r)) - r.rssi_dbm) <= 0.006;
  return n;
}

IndicatorSummary nlos_indicator(const std::vector<HanyangFile>& files, bool los, GapSource source) {
  std::vector<double> v;
  for (const auto& f : files)
    if (f.los == los)
      for (const auto& r : f.rows) v.push_back(first_path_gap_db(r, source));
  IndicatorSummary s;
  s.db = ft::signed_stats(v);
  if (!v.empty()) {
    std::vector<double> sorted = v;
    std::sort(sorted.begin(), sorted.end());
    const std::size_t m = sorted.size() / 2;
    s.median_db = sorted.size() % 2 ? sorted[m] : 0.5 * (sorted[m - 1] + sorted[m]);
  }
  for (double x : v) {
    s.above_6db += x > 6.0;
    s.above_10db += x > 10.0;
  }
  if (!v.empty()) {
    s.above_6db /= static_cast<double>(v.size());
    s.above_10db /= static_cast<double>(v.size());
  }
  return s;
}

PooledEvaluation pool(const DatasetAnalysis& a, bool los, bool held_out, SignedStats FileAnalysis::*which) {
  PooledEvaluation p;
  for (const auto& fa : a.files) {
    if (fa.file->los != los || fa.held_out != held_out || fa.file->rows.empty()) continue;
    const SignedStats& s = fa.*which;
    ++p.files;
    p.rows += s.n;
    p.mean_abs_bias_m += std::fabs(s.mean);
    p.max_abs_bias_m = std::max(p.max_abs_bias_m, std::fabs(s.mean));
    p.mean_std_m += s.std;
  }
  if (p.files > 0) {
    p.mean_abs_bias_m /= static_cast<double>(p.files);
    p.mean_std_m /= static_cast<double>(p.files);
  }
  return p;
}

}  // namespace uwbfuse::tests::twr
