#pragma once
// The checks of docs/twr.md on the Hanyang static recordings, shared by the test and the report
// tool so both print and assert the same numbers.
#include <cstddef>
#include <vector>

#include "fusion/twr/range_calibration.h"
#include "tests/fusion_twr/hanyang_static.h"

namespace uwbfuse::tests::twr {

using fusion::twr::LinearRangeCalibration;
using fusion::twr::SignedStats;

// The firmware's `Distance` is c_air * tick / 2 * (rtd_init - rtd_resp + k) with k a whole number
// of ticks (its clock-offset correction of the reply, from the unlogged carrier integrator).
// A row matches when the implied k is within this many ticks of an integer (the column has 1 um
// resolution = 4e-4 ticks) ...
inline constexpr double kFirmwareIntegerTolTicks = 0.002;
// ... and k / rtd_resp is a plausible crystal offset.
inline constexpr double kFirmwareMaxOffsetPpm = 3.0;

struct FileAnalysis {
  const HanyangFile* file = nullptr;
  bool held_out = true;             // not used to fit the calibration
  std::size_t wrap_mismatches = 0;  // rows whose intervals from raw *_ts differ from rtd_* columns
  std::size_t firmware_matches = 0; // rows the integer-tick firmware model reproduces
  SignedStats comp_minus_fw;        // m; computed = Eq. 3 from raw timestamps, c_air, no drift term
  SignedStats comp_minus_true;      // m
  SignedStats fw_minus_true;        // m
  SignedStats cal_comp_minus_true;  // m; computed after the linear fit on computed distances
  SignedStats cal_fw_minus_true;    // m; firmware distance after the linear fit on firmware distances
  SignedStats ad_fw_minus_true;     // m; firmware distance after the antenna-delay-only fit
  SignedStats fw_offset_ppm;        // the firmware's implied responder clock offset, ppm
  SignedStats nlos_indicator_db;    // RSSI - RSSI_fp, dB
};

struct DatasetAnalysis {
  std::vector<FileAnalysis> files;
  LinearRangeCalibration cal_comp;  // fit on the fitting LOS files, computed distances
  LinearRangeCalibration cal_fw;    // same, firmware distances
  double antenna_delay_ticks = 0;   // scale-1 fit on the fitting LOS files, firmware distances
  std::size_t fit_rows = 0;
};

// LOS files with D divisible by 4 m fit the calibration; the other LOS files and every NLOS file
// are held out for evaluation.
bool used_for_fit(const HanyangFile& f);

DatasetAnalysis analyse(const std::vector<HanyangFile>& files);

// Pools the held-out (or fitting) files of one condition: mean over files of |bias| and of std.
struct PooledEvaluation {
  std::size_t files = 0, rows = 0;
  double mean_abs_bias_m = 0, max_abs_bias_m = 0, mean_std_m = 0;
};
// Total minus first-path receive power of one row, dB, two ways:
//   Firmware:  the logged `RSSI(dBm)` - `RSSI_fp(dBm)`, as the firmware computed them;
//   Registers: recomputed from the logged registers with the DW1000 user manual's formulas
//              (drivers/parsers/dw1000_rx_power.h, the raw-twr parser's; 64 MHz PRF, whose
//              constant reproduces the RSSI column). They differ because the firmware's RSSI_fp
//              is the manual's formula with FP_AMPL2 in place of FP_AMPL3 (docs/twr.md).
enum class GapSource { Firmware, Registers };
double first_path_gap_db(const HanyangRow& r, GapSource source);
// The rows whose RSSI recomputed from the registers equals the logged RSSI to its two decimals
// (0.006 dB: the rounding of the firmware's arithmetic).
std::size_t rows_with_reproduced_rssi(const std::vector<HanyangFile>& files);

// The gap over every row of one condition, and the share of rows above the usual thresholds
// (Decawave APS006: < 6 dB likely LOS, > 10 dB likely NLOS).
struct IndicatorSummary {
  SignedStats db;
  double median_db = 0;
  double above_6db = 0, above_10db = 0;  // fractions of rows
};
IndicatorSummary nlos_indicator(const std::vector<HanyangFile>& files, bool los,
                                GapSource source = GapSource::Firmware);

PooledEvaluation pool(const DatasetAnalysis& a, bool los, bool held_out, SignedStats FileAnalysis::*which);

}  // namespace uwbfuse::tests::twr
