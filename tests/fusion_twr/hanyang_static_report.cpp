// Prints docs/twr.md's table for the Hanyang static recordings:
//   twr_hanyang_report [<datasets dir>]   (default: the configured UWBFUSE_DATASETS_DIR)
#include <cstdio>
#include <exception>
#include <filesystem>

#include "tests/fusion_twr/hanyang_analysis.h"

using namespace uwbfuse::tests::twr;

namespace {

void print_pool(const DatasetAnalysis& a, const char* name, SignedStats FileAnalysis::*which) {
  for (const bool los : {true, false})
    for (const bool held : {false, true}) {
      const auto p = pool(a, los, held, which);
      if (p.files == 0) continue;
      std::printf("| %s | %s | %s | %zu | %zu | %.1f | %.1f | %.1f |\n", name, los ? "LOS" : "NLOS",
                  held ? "held out" : "fit", p.files, p.rows, 1e3 * p.mean_abs_bias_m, 1e3 * p.max_abs_bias_m,
                  1e3 * p.mean_std_m);
    }
}

}  // namespace

int main(int argc, char** argv) try {
  const std::filesystem::path root =
      std::filesystem::path(argc > 1 ? argv[1] : UWBFUSE_DATASETS_DIR) / "hanyang-outdoor" / "Static_measurements";
  const auto files = load_hanyang_static(root);
  if (files.empty()) {
    std::fprintf(stderr, "no recordings under %s\n", root.string().c_str());
    return 2;
  }
  const auto a = analyse(files);
  std::size_t rows = 0, wraps = 0, matches = 0, summary = 0, bad = 0;
  for (const auto& fa : a.files) {
    rows += fa.file->rows.size();
    wraps += fa.wrap_mismatches;
    matches += fa.firmware_matches;
    summary += fa.file->summary_lines;
    bad += fa.file->bad_lines;
  }
  std::printf("Files %zu, rows %zu (skipped: %zu trailer lines, %zu unparsable rows).\n", files.size(), rows,
              summary, bad);
  std::printf("Raw-timestamp intervals (mod 2^32) differing from rtd_init/rtd_resp: %zu rows.\n", wraps);
  std::printf("Rows reproduced by the firmware model (c/1.0003, integer-tick reply correction within %.3f ticks, "
              "|offset| <= %.0f ppm): %zu of %zu (%.2f %%).\n",
              kFirmwareIntegerTolTicks, kFirmwareMaxOffsetPpm, matches, rows, 100.0 * matches / rows);
  std::printf("Calibration fit on %zu rows of LOS files with D %% 4 m == 0:\n", a.fit_rows);
  std::printf("  computed: d_true = %.6f * d + %.4f m\n", a.cal_comp.scale, a.cal_comp.offset_m);
  std::printf("  firmware: d_true = %.6f * d + %.4f m; antenna-delay-only fit: %.1f ticks (%.1f mm)\n\n",
              a.cal_fw.scale, a.cal_fw.offset_m, a.antenna_delay_ticks,
              -1e3 * uwbfuse::fusion::twr::antenna_delay_calibration(a.antenna_delay_ticks).offset_m);

  std::printf("| cond | h_anchor m | D m | true m | N | comp-fw mm | comp-true mm | fw-true mm | cal comp-true mm "
              "| cal fw-true mm | set | fw offset ppm | RSSI-RSSI_fp dB |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  auto ms = [](const SignedStats& s) {
    static char buf[4][48];
    static int i = 0;
    i = (i + 1) % 4;
    std::snprintf(buf[i], sizeof buf[i], "%+.0f ± %.0f", 1e3 * s.mean, 1e3 * s.std);
    return buf[i];
  };
  for (const auto& fa : a.files) {
    const auto& f = *fa.file;
    std::printf("| %s | %.1f | %.0f | %.3f | %zu | %s | %s | %s | ", f.los ? "LOS" : "NLOS", f.anchor_height_m,
                f.horizontal_m, f.truth_m, f.rows.size(), ms(fa.comp_minus_fw), ms(fa.comp_minus_true),
                ms(fa.fw_minus_true));
    std::printf("%s | %s | %s | %+.2f ± %.2f | %.2f ± %.2f |\n", ms(fa.cal_comp_minus_true), ms(fa.cal_fw_minus_true),
                fa.held_out ? "held out" : "fit", fa.fw_offset_ppm.mean, fa.fw_offset_ppm.std,
                fa.nlos_indicator_db.mean, fa.nlos_indicator_db.std);
  }

  std::printf("\n| distance | cond | set | files | rows | mean abs bias mm | max abs bias mm | mean std mm |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  print_pool(a, "computed, raw", &FileAnalysis::comp_minus_true);
  print_pool(a, "firmware, raw", &FileAnalysis::fw_minus_true);
  print_pool(a, "computed, calibrated", &FileAnalysis::cal_comp_minus_true);
  print_pool(a, "firmware, calibrated", &FileAnalysis::cal_fw_minus_true);
  print_pool(a, "firmware, antenna delay only", &FileAnalysis::ad_fw_minus_true);

  std::printf("\nRSSI recomputed from the registers (user manual, 64 MHz PRF) equal to the logged RSSI within "
              "0.006 dB: %zu of %zu rows.\n", rows_with_reproduced_rssi(files), rows);
  std::printf("\n| cond | rssi - fp_rssi from | rows | mean dB | std dB | median dB | rows > 6 dB | rows > 10 dB |\n"
              "|---|---|---|---|---|---|---|---|\n");
  for (const bool los : {true, false})
    for (const auto source : {GapSource::Firmware, GapSource::Registers}) {
      const auto s = nlos_indicator(files, los, source);
      std::printf("| %s | %s | %zu | %.2f | %.2f | %.2f | %.1f %% | %.1f %% |\n", los ? "LOS" : "NLOS",
                  source == GapSource::Firmware ? "firmware columns" : "registers (user manual)", s.db.n, s.db.mean,
                  s.db.std, s.median_db, 100 * s.above_6db, 100 * s.above_10db);
    }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "twr_hanyang_report: %s\n", e.what());
  return 1;
}
