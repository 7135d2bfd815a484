#include "drivers/time/clock_aligner.h"

#include <algorithm>
#include <cmath>

namespace uwbfuse::drivers {

ClockAligner::ClockAligner(const ClockAlignerConfig& config) : cfg_(config) {
  cfg_.blocks = std::clamp(cfg_.blocks, 2, kMaxBlocks);
  if (!(cfg_.block_s > 0.0)) cfg_.block_s = 1.0;
}

void ClockAligner::reset() {
  started_ = false;
  last_u_ = 0.0;
  ring_head_ = ring_size_ = 0;
  block_open_ = false;
  offset_ = rate_ = ref_u_ = 0.0;
  run_ = false;
}

double ClockAligner::unwrap(double device_s) {
  const double period = cfg_.wrap_period_s;
  double u = device_s + (period > 0.0 ? static_cast<double>(wraps_) * period : 0.0);
  if (period > 0.0 && started_) {
    if (u - last_u_ < -period / 2) {
      ++wraps_;
      u += period;
    } else if (u - last_u_ > period / 2) {
      u -= period;   // a late message from before the latest wrap
    }
  }
  return u;
}

double ClockAligner::align(double device_s, double arrival_s) {
  double u = unwrap(device_s);
  double o = arrival_s - u;
  if (started_) {
    // Latency only ever raises (arrival - device); a drop means the device clock jumped forward,
    // and device time running backwards (not a wrap) means it restarted.
    const bool backwards = u < last_u_ - cfg_.reset_threshold_s;
    const bool jumped = o < offset_at(u) - cfg_.reset_threshold_s;
    if (backwards || jumped) {
      ++jumps_;
      const std::uint64_t keep_wraps = wraps_;
      reset();
      wraps_ = keep_wraps;
      u = device_s + (cfg_.wrap_period_s > 0.0 ? static_cast<double>(wraps_) * cfg_.wrap_period_s : 0.0);
      o = arrival_s - u;
    }
  }
  if (!started_) {
    started_ = true;
    last_u_ = u;
  }
  const bool has_line = block_open_;   // false for the first message after a (re)start
  const Line before{offset_, rate_, ref_u_};
  last_u_ = std::max(last_u_, u);
  ++samples_;
  add_point(u, o);
  place_line();
  if (has_line) watch(u, o, before);
  return u + offset_at(u) - cfg_.min_latency_s;
}

// Single late messages (spikes) end a run at the next normal one; a draining queue fails the
// spread test. What is left is a level change: every message off by about the same amount.
void ClockAligner::watch(double u, double o, const Line& before) {
  const double margin = cfg_.relearn_margin_s;
  if (run_) {
    const double r = o - run_line_.at(u);
    const bool same_side = run_lo_ > 0 ? r > margin : r < -margin;
    const double lo = std::min(run_lo_, r), hi = std::max(run_hi_, r);
    if (same_side && hi - lo <= cfg_.relearn_spread_s) {
      run_lo_ = lo;
      run_hi_ = hi;
      ++run_count_;
      if (run_count_ >= cfg_.relearn_min_messages && std::fabs(u - run_start_u_) >= cfg_.relearn_after_s) {
        relearn(lo);   // the run's lower envelope: its latency is never negative either
        last_u_ = u;   // a step back: device time continues from here
        rate_ = run_line_.rate;   // place_line starts from it; a fit across the step may have tilted it
        place_line();
        run_ = false;
      }
      return;
    }
    run_ = false;
  }
  // Against the line before this message (place_line may already have moved it onto a lower one).
  const double r = o - before.at(u);
  if (std::fabs(r) > margin) {
    run_ = true;
    run_line_ = before;
    run_start_u_ = u;
    run_lo_ = run_hi_ = r;
    run_count_ = 1;
  }
}

// Moves every window point of the old level by d; points already on the new level (within the
// spread of d) stay.
void ClockAligner::relearn(double d) {
  ++relearns_;
  const auto shift = [&](Point& p) {
    const double r = p.o - run_line_.at(p.u);
    if (std::fabs(r - d) > cfg_.relearn_spread_s) p.o += d;
  };
  for (int i = 0; i < ring_size_; ++i) shift(ring_[(ring_head_ + i) % kMaxBlocks]);
  if (block_open_) shift(block_min_);
}

void ClockAligner::add_point(double u, double o) {
  // A block closes once it spans block_s and holds enough messages for its minimum to mean
  // something (a 10 Hz stream gets 2 s blocks), or after 10 block_s whatever it holds.
  const double span = u - block_start_;
  if (block_open_ && ((span >= cfg_.block_s && block_count_ >= cfg_.block_min_messages) ||
                      span >= 10.0 * cfg_.block_s)) {
    ring_[(ring_head_ + ring_size_) % kMaxBlocks] = block_min_;
    if (ring_size_ < cfg_.blocks) {
      ++ring_size_;
    } else {
      ring_head_ = (ring_head_ + 1) % kMaxBlocks;   // oldest block leaves the window
    }
    block_open_ = false;
  }
  if (!block_open_) {
    block_open_ = true;
    block_start_ = u;
    block_min_ = {u, o};
    block_count_ = 1;
  } else {
    ++block_count_;
    if (o < block_min_.o) block_min_ = {u, o};
  }
}

// Rate: the slope between the lowest block minimum of the oldest third of the window and that of
// the newest third. Both are minima over many messages, so they sit close to the true offset, and
// they are at least a third of the window apart, so the slope is steady (a lower-hull edge would
// be the textbook estimator, but its edges can be one block long and tilt wildly). Then the line
// is lowered onto the lowest minimum: latency is never negative. Blocks whose every message was
// late (a USB stall) are never a minimum and have no influence. Few blocks give a noisy slope, so
// drift is only fitted from kMinDriftBlocks closed blocks on; before that the offset is the plain
// minimum.
void ClockAligner::place_line() {
  std::array<Point, kMaxBlocks + 1> pts;
  int n = 0;
  for (int i = 0; i < ring_size_; ++i) pts[n++] = ring_[(ring_head_ + i) % kMaxBlocks];
  pts[n++] = block_min_;   // the block being filled: always the latest in device time
  ref_u_ = last_u_;

  if (cfg_.estimate_drift && ring_size_ >= kMinDriftBlocks) {
    // "Lowest" is judged after removing the current slope, otherwise the trend itself picks the
    // minima (the latest block of a third when the offset falls); a few fixed-point steps from the
    // previous estimate settle it.
    const int third = ring_size_ / 3;   // closed blocks only: the open one has too few messages
    for (int iter = 0; iter < 3; ++iter) {
      const auto level = [&](int i) { return pts[i].o - rate_ * (pts[i].u - ref_u_); };
      int lo = 0, hi = ring_size_ - 1;
      for (int i = 1; i < third; ++i)
        if (level(i) < level(lo)) lo = i;
      for (int i = ring_size_ - third; i < ring_size_; ++i)
        if (level(i) < level(hi)) hi = i;
      if (!(pts[hi].u > pts[lo].u)) break;
      rate_ = (pts[hi].o - pts[lo].o) / (pts[hi].u - pts[lo].u);
    }
  } else {
    rate_ = 0.0;
  }
  double lowest = pts[0].o - rate_ * (pts[0].u - ref_u_);
  for (int i = 1; i < n; ++i) lowest = std::min(lowest, pts[i].o - rate_ * (pts[i].u - ref_u_));
  offset_ = lowest;
}

}  // namespace uwbfuse::drivers
