#pragma once
// Maps timestamps of a device clock to the run clock from the arrival time of each message.
// Model: arrival = device + offset(device) + latency, latency >= 0 (serial/USB queueing jitter).
// Because latency is never negative, the lower envelope of (arrival - device) is the offset:
// we take the minimum per block of device time, keep the last N block minima (bounded ring), fit
// the drift from the lowest minima of the window's oldest and newest thirds, and lower the line
// onto the lowest minimum (details in clock_aligner.cpp).
// A clock that falls behind the line without a jump (a step back under reset_threshold_s, or a
// latency that rises and stays) is not a minimum, so the line would keep it as latency for a whole
// window; instead, when every message for relearn_after_s sits on the same side of the line by more
// than relearn_margin_s, and those offsets agree within relearn_spread_s (a queue draining after a
// stall does not: its latency falls), the window is shifted onto the new level (relearns()).
// Device timestamps may wrap (e.g. a uint32 millisecond counter); they are unwrapped first.
// Stamps are assumed truncated to their resolution (as ms counters are), never rounded up.
#include <array>
#include <cstdint>

namespace uwbfuse::drivers {

struct ClockAlignerConfig {
  double wrap_period_s = 4294967.296;  // 2^32 ms; 0 = the device clock never wraps
  double block_s = 1.0;                // device-time span of one minimum block (at least)
  int block_min_messages = 20;         // ...and the messages it holds (at least)
  int blocks = 32;                     // block minima kept (2..kMaxBlocks); window = blocks*block_s
  bool estimate_drift = true;          // fit offset + rate; false: constant offset (window min)
  double min_latency_s = 0.0;          // known minimum transport latency, subtracted
  double reset_threshold_s = 1.0;      // clock jumps larger than this restart the estimate
  double relearn_margin_s = 0.05;      // offsets this far off the line (s, >> jitter) are suspect...
  double relearn_after_s = 1.0;        // ...for this long in device time (s)...
  int relearn_min_messages = 20;       // ...and this many messages in a row...
  double relearn_spread_s = 0.05;      // ...agreeing within this (s): then the window is re-anchored
};

class ClockAligner {
 public:
  static constexpr int kMaxBlocks = 64;
  static constexpr int kMinDriftBlocks = 12;

  explicit ClockAligner(const ClockAlignerConfig& config = {});

  // device_s: the message's device timestamp (seconds, possibly wrapped); arrival_s: when it
  // arrived, on the run clock. Returns the device timestamp on the run clock.
  double align(double device_s, double arrival_s);

  // Forget everything (e.g. the device was re-plugged).
  void reset();

  double offset_s() const { return offset_at(last_u_); }   // run - device at the latest sample
  double drift() const { return rate_; }                   // d(offset)/d(device time), s/s
  std::uint64_t samples() const { return samples_; }
  std::uint64_t wraps() const { return wraps_; }
  std::uint64_t clock_jumps() const { return jumps_; }     // automatic restarts
  std::uint64_t relearns() const { return relearns_; }     // re-anchored offsets (see above)

 private:
  struct Point {
    double u = 0.0;   // unwrapped device time, s
    double o = 0.0;   // arrival - device, s
  };

  double unwrap(double device_s);
  void add_point(double u, double o);
  void place_line();
  struct Line {
    double offset = 0.0, rate = 0.0, ref_u = 0.0;
    double at(double u) const { return offset + rate * (u - ref_u); }
  };
  void watch(double u, double o, const Line& before);
  void relearn(double d);
  double offset_at(double u) const { return offset_ + rate_ * (u - ref_u_); }

  ClockAlignerConfig cfg_;
  // Unwrapping
  bool started_ = false;
  double last_u_ = 0.0;
  std::uint64_t wraps_ = 0;
  // Block minima: closed blocks in a ring, plus the block being filled.
  std::array<Point, kMaxBlocks> ring_{};
  int ring_head_ = 0, ring_size_ = 0;
  bool block_open_ = false;
  double block_start_ = 0.0;
  Point block_min_;
  int block_count_ = 0;
  // Current estimate
  double offset_ = 0.0, rate_ = 0.0, ref_u_ = 0.0;
  std::uint64_t samples_ = 0;
  std::uint64_t jumps_ = 0;
  // A run of messages off the line on one side, judged against the line as it was at its start
  // (a line that follows a lower level at once must not hide the run).
  bool run_ = false;
  Line run_line_;
  double run_start_u_ = 0.0, run_lo_ = 0.0, run_hi_ = 0.0;
  int run_count_ = 0;
  std::uint64_t relearns_ = 0;
};

}  // namespace uwbfuse::drivers
