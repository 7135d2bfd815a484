#pragma once
// DW1000 receive power from the chip's receive diagnostics, DW1000 User Manual section 4.7.1
// ("Estimating the signal power in the first path" and "... the receive signal power"):
//   first path: 10 log10((F1^2 + F2^2 + F3^2) / N^2) - A   dBm
//   total:      10 log10(C * 2^17 / N^2) - A               dBm
// F1..F3 = FP_AMPL1 (register RX_TIME), FP_AMPL2, FP_AMPL3 (RX_FQUAL): the first path's amplitude
// at three points; C = CIR_PWR (RX_FQUAL), the channel impulse response power; N = RXPACC
// (RX_FINFO), the preamble symbols accumulated; A = 113.77 at 16 MHz PRF, 121.74 at 64 MHz.
// Decawave's driver returns exactly these as dwt_rxdiag_t (firstPathAmp1..3, maxGrowthCIR,
// rxPreamCount). Total minus first-path power is the NLOS indicator of Decawave APS006: the gap
// grows when the direct path is attenuated relative to the reflections.
// Header-only and free of I/O, so the Hanyang dataset checks (tests/fusion_twr) use the very
// formulas the raw-twr parser uses.
#include <cmath>
#include <cstdint>
#include <limits>

namespace uwbfuse::drivers::dw1000 {

enum class Prf : std::uint8_t { Mhz16, Mhz64 };

// The user manual's constant A, dB.
inline constexpr double kPrf16ConstantDb = 113.77;
inline constexpr double kPrf64ConstantDb = 121.74;
inline constexpr double prf_constant_db(Prf prf) { return prf == Prf::Mhz16 ? kPrf16ConstantDb : kPrf64ConstantDb; }

// One reception's diagnostics, register values as the chip reports them.
struct RxDiagnostics {
  Prf prf = Prf::Mhz64;
  std::uint16_t fp_ampl1 = 0, fp_ampl2 = 0, fp_ampl3 = 0;   // FP_AMPL1..3
  std::uint16_t cir_pwr = 0;                                // CIR_PWR
  std::uint16_t rxpacc = 0;                                 // RXPACC, 12 bits
};

// dBm; NaN when the registers hold no estimate (N = 0, or zero power: the log would be -inf).
inline double first_path_power_dbm(const RxDiagnostics& d) {
  const double f1 = d.fp_ampl1, f2 = d.fp_ampl2, f3 = d.fp_ampl3, n = d.rxpacc;
  const double v = 10.0 * std::log10((f1 * f1 + f2 * f2 + f3 * f3) / (n * n)) - prf_constant_db(d.prf);
  return std::isfinite(v) ? v : std::numeric_limits<double>::quiet_NaN();
}

inline double rx_power_dbm(const RxDiagnostics& d) {
  const double n = d.rxpacc;
  const double v = 10.0 * std::log10(static_cast<double>(d.cir_pwr) * 131072.0 / (n * n)) - prf_constant_db(d.prf);
  return std::isfinite(v) ? v : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace uwbfuse::drivers::dw1000
