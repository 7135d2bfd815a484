#pragma once
// Reader for the Hanyang outdoor dataset's static DW1000 recordings
// (Static_measurements/{LOS,NLOS}/height_<h>cm/<D>m.csv, see /work/shared/datasets/README.md).
// Test and report support only: fusion/ stays free of I/O.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace uwbfuse::tests::twr {

struct HanyangRow {
  double host_time_s = 0;      // `timestamp`, unix seconds
  double distance_fw_m = 0;    // `Distance`, what the firmware reported
  double rssi_dbm = 0;         // `RSSI(dBm)`
  double rssi_fp_dbm = 0;      // `RSSI_fp(dBm)`
  // The DW1000 receive-diagnostics registers the firmware logged beside them (register values):
  // `FirstPathAmp1..3` (FP_AMPL1..3), `Max Growth CIR` (CIR_PWR), `Rx Preamble Count` (RXPACC).
  std::uint16_t fp_ampl1 = 0, fp_ampl2 = 0, fp_ampl3 = 0, cir_pwr = 0, rxpacc = 0;
  std::int64_t rtd_init = 0, rtd_resp = 0;                               // ticks, int32 in the file
  std::int64_t poll_tx = 0, poll_rx = 0, resp_tx = 0, resp_rx = 0;       // ticks, low 32 bits, signed
};

struct HanyangFile {
  std::string path;
  bool los = true;
  double anchor_height_m = 0;  // from the folder name
  double horizontal_m = 0;     // D, from the file name
  double truth_m = 0;          // sqrt(D^2 + (h_anchor - 1.0 m)^2); the tag is 1.0 m high
  std::vector<HanyangRow> rows;
  std::size_t summary_lines = 0;  // the per-file "Distance Mean,..." trailer lines (skipped)
  std::size_t bad_lines = 0;      // rows with the full field count that failed to parse (skipped)
};

// Files larger than this are rejected rather than read without bound (the real ones hold ~90 rows).
inline constexpr std::size_t kMaxRowsPerFile = 100000;

// Reads one file; throws std::runtime_error with the path on a missing file, a header without the
// needed columns or more than kMaxRowsPerFile rows.
HanyangFile read_hanyang_static_csv(const std::filesystem::path& path, bool los, double anchor_height_m,
                                    double horizontal_m);

// Every <D>m.csv under <root>/{LOS,NLOS}/height_<h>cm/, sorted by condition (LOS first), height,
// D. Empty when root does not exist.
std::vector<HanyangFile> load_hanyang_static(const std::filesystem::path& static_root);

}  // namespace uwbfuse::tests::twr
