// Eq. 3 and the range calibration on the real Hanyang DW1000 recordings (docs/twr.md). Exits with
// 77 (CTest: skipped) when the datasets folder is absent; $UWBFUSE_DATASETS_DIR overrides the
// configured folder.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "fusion/twr/time_of_flight.h"
#include "tests/fusion_twr/hanyang_analysis.h"

using namespace uwbfuse::tests::twr;
namespace ft = uwbfuse::fusion::twr;

namespace {

const std::vector<HanyangFile>& dataset() {
  static const std::vector<HanyangFile> files = [] {
    // The environment may point elsewhere than the configured folder (e.g. to check the skip).
    const char* env = std::getenv("UWBFUSE_DATASETS_DIR");
    const auto root = std::filesystem::path(env && *env ? env : UWBFUSE_DATASETS_DIR) / "hanyang-outdoor" /
                      "Static_measurements";
    auto f = load_hanyang_static(root);
    if (f.empty()) {
      std::printf("SKIPPED fusion.twr.hanyang_static: no recordings under %s\n", root.string().c_str());
      std::fflush(stdout);
      std::exit(77);
    }
    return f;
  }();
  return files;
}

const DatasetAnalysis& analysis() {
  static const DatasetAnalysis a = analyse(dataset());
  return a;
}

}  // namespace

TEST_CASE("fusion.twr.hanyang: every row parses and both conditions are present", "[twr][dataset]") {
  std::size_t los = 0, nlos = 0;
  for (const auto& f : dataset()) {
    INFO(f.path);
    CHECK(f.bad_lines == 0);
    CHECK(f.rows.size() >= 50);
    (f.los ? los : nlos) += 1;
  }
  CHECK(los > 0);
  CHECK(nlos > 0);
}

TEST_CASE("fusion.twr.hanyang: intervals from the raw 32-bit timestamps equal rtd_init / rtd_resp",
          "[twr][dataset]") {
  std::size_t rows = 0, mismatches = 0, wrapped = 0;
  for (const auto& fa : analysis().files) {
    rows += fa.file->rows.size();
    mismatches += fa.wrap_mismatches;
    for (const auto& r : fa.file->rows) wrapped += (r.resp_rx < r.poll_tx) || (r.resp_tx < r.poll_rx);
  }
  CHECK(mismatches == 0);
  CHECK(wrapped > 0);  // the signed 32-bit wrap really occurs in the data, so the check means something
  CHECK(rows > 0);
}

TEST_CASE("fusion.twr.hanyang: the firmware Distance is Eq. 3 at c/1.0003 plus a whole-tick clock correction",
          "[twr][dataset]") {
  // Tolerance: the firmware's number minus ours is an integer number of ticks (to 0.002 ticks,
  // 5 um) worth at most a 3 ppm clock offset on the reply, for >= 99 % of rows.
  std::size_t rows = 0, matches = 0, vacuum_matches = 0;
  const double vac_tick_m = ft::ticks_to_metres(1.0, ft::kSpeedOfLightVacuum) / 2.0;
  for (const auto& fa : analysis().files) {
    rows += fa.file->rows.size();
    matches += fa.firmware_matches;
    for (const auto& r : fa.file->rows) {
      // Negative control: the same model with the vacuum speed of light.
      const double k = r.distance_fw_m / vac_tick_m - static_cast<double>(r.rtd_init - r.rtd_resp);
      vacuum_matches += std::fabs(k - std::round(k)) <= kFirmwareIntegerTolTicks;
    }
  }
  INFO("rows " << rows << ", matches " << matches << ", with vacuum c " << vacuum_matches);
  CHECK(static_cast<double>(matches) >= 0.99 * static_cast<double>(rows));
  CHECK(static_cast<double>(vacuum_matches) < 0.05 * static_cast<double>(rows));
}

TEST_CASE("fusion.twr.hanyang: LOS calibration, evaluated on held-out files", "[twr][dataset]") {
  const auto& a = analysis();
  const auto raw = pool(a, true, true, &FileAnalysis::fw_minus_true);
  const auto cal = pool(a, true, true, &FileAnalysis::cal_fw_minus_true);
  INFO("held-out LOS mean |bias| raw " << raw.mean_abs_bias_m << " m, calibrated " << cal.mean_abs_bias_m
                                       << " m, max " << cal.max_abs_bias_m << " m");
  REQUIRE(cal.files > 0);
  // Stated bounds (docs/twr.md): mean |bias| of held-out LOS files < 5 cm, every file < 15 cm,
  // and at least a four-fold improvement over the uncalibrated ranges.
  CHECK(cal.mean_abs_bias_m < 0.05);
  CHECK(cal.max_abs_bias_m < 0.15);
  CHECK(raw.mean_abs_bias_m > 4.0 * cal.mean_abs_bias_m);
  // A range bias is a few parts per thousand of scale at most; more would mean a unit error.
  CHECK(std::fabs(a.cal_fw.scale - 1.0) < 0.01);
}

TEST_CASE("fusion.twr.hanyang: NLOS ranges read long after the LOS calibration", "[twr][dataset]") {
  const auto& a = analysis();
  double los = 0, nlos = 0;
  std::size_t nl = 0, nn = 0;
  for (const auto& fa : a.files) {
    if (!fa.held_out) continue;
    (fa.file->los ? los : nlos) += fa.cal_fw_minus_true.mean;
    (fa.file->los ? nl : nn) += 1;
  }
  REQUIRE(nl > 0);
  REQUIRE(nn > 0);
  los /= static_cast<double>(nl);
  nlos /= static_cast<double>(nn);
  INFO("mean signed bias LOS " << los << " m, NLOS " << nlos << " m");
  CHECK(nlos > los + 0.03);  // the blocked path is longer
}

TEST_CASE("fusion.twr.hanyang: RSSI - RSSI_fp does not flag these NLOS recordings", "[twr][dataset]") {
  // A finding, kept as a check so a column mix-up (e.g. RSSI_fp read as RSSI) would show: both
  // conditions sit well under Decawave's 6 dB "likely LOS" threshold, whether the gap is the
  // firmware's or recomputed from the registers with the user manual's formulas.
  for (const auto source : {GapSource::Firmware, GapSource::Registers})
    for (const bool los : {true, false}) {
      const auto s = nlos_indicator(dataset(), los, source);
      INFO((source == GapSource::Firmware ? "firmware " : "registers ")
           << (los ? "LOS" : "NLOS") << " mean " << s.db.mean << " dB, median " << s.median_db << " dB, > 6 dB: "
           << s.above_6db);
      CHECK(s.db.mean > 0.0);
      CHECK(s.db.mean < 3.0);
      CHECK(s.above_6db < 0.05);
    }
}

TEST_CASE("fusion.twr.hanyang: the registers give the logged RSSI; the NLOS gap is not larger than the LOS gap",
          "[twr][dataset]") {
  // The raw-twr parser's formulas (drivers/parsers/dw1000_rx_power.h) on every logged register
  // set give the firmware's RSSI column (measured: every row, worst 0.0050 dB).
  std::size_t rows = 0;
  for (const auto& f : dataset()) rows += f.rows.size();
  CHECK(rows_with_reproduced_rssi(dataset()) == rows);
  for (const auto source : {GapSource::Firmware, GapSource::Registers}) {
    const auto los = nlos_indicator(dataset(), true, source), nlos = nlos_indicator(dataset(), false, source);
    INFO((source == GapSource::Firmware ? "firmware" : "registers") << ": median LOS " << los.median_db
                                                                    << " dB, NLOS " << nlos.median_db << " dB");
    // Measured (docs/twr.md): the NLOS median is 0.22 dB (firmware) / 0.20 dB (registers) *below*
    // the LOS median, and not one NLOS row passes 6 dB. An indicator that worked would put NLOS
    // several dB above LOS; the bounds leave 0.5 dB for a re-cut of the data, no more.
    CHECK(std::fabs(nlos.median_db - los.median_db) < 0.5);
    CHECK(nlos.above_6db == 0.0);
    CHECK(nlos.above_10db == 0.0);
  }
  // Recomputed with FP_AMPL3 (the manual), the gap is tighter than the firmware's (measured std
  // 0.49 against 0.86 dB in LOS): the firmware's F2-for-F3 adds the F2/F3 difference as noise.
  CHECK(nlos_indicator(dataset(), true, GapSource::Registers).db.std <
        nlos_indicator(dataset(), true, GapSource::Firmware).db.std);
  // ... and puts the first path above the total in many rows (measured 21.5 % LOS, 27.8 % NLOS),
  // which the registers never do.
  std::size_t firmware_negative = 0, registers_negative = 0;
  for (const auto& f : dataset())
    for (const auto& r : f.rows) {
      firmware_negative += first_path_gap_db(r, GapSource::Firmware) < 0.0;
      registers_negative += first_path_gap_db(r, GapSource::Registers) < 0.0;
    }
  CHECK(registers_negative == 0);
  CHECK(firmware_negative > rows / 10);
}
