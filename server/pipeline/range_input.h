#pragma once
// One device range as the fusion engine takes it: the anchor's index in the engine's anchor
// table, the distance, and the DW1000 receive powers passed through unchanged (NaN: the device
// did not report them), so the estimator can weigh a range by its first-path gap (NLOS).
#include "drivers/measurement.h"
#include "fusion/types/measurements.h"

namespace uwbfuse::pipeline {

inline fusion::Range to_range(const drivers::AnchorRange& r, int anchor_index) {
  fusion::Range out;
  out.anchor = anchor_index;
  out.d = r.d;               // m
  out.rssi = r.rssi;         // dBm, total received power
  out.fp_rssi = r.fp_rssi;   // dBm, first-path power
  return out;
}

}  // namespace uwbfuse::pipeline
