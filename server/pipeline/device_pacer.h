#pragma once
// `file:PATH?pace=device`: when each message of a capture is due, from its own device timestamp,
// so a capture replays at the pace the device sent it. The first message is due at once; each
// later one `(t - t_first) / speed` wall-clock seconds after it. The device clock's wrap (e.g.
// TREK1000's 32-bit ms counter) is unwrapped; a jump back (device restart) or a gap longer than
// kMaxGap starts a new base, so a capture that spans a reboot or a pause does not stall the run.
#include <algorithm>
#include <cmath>
#include <limits>

namespace uwbfuse::pipeline {

class DevicePacer {
 public:
  static constexpr double kMaxGap = 10.0;  // device s: a longer silence is not waited out

  DevicePacer(double speed, double wrap_period_s) : speed_(speed), wrap_(wrap_period_s) {}

  // The wall-clock time (same clock as `now_s`) at which a message stamped `device_t` is due.
  // A message without a time (NaN) is due at once.
  double due(double device_t, double now_s) {
    if (!std::isfinite(device_t)) return now_s;
    double t = device_t + unwrap_;
    if (started_ && t < last_ && wrap_ > 0 && last_ - t > wrap_ / 2) {  // the counter wrapped
      unwrap_ += wrap_;
      t += wrap_;
    }
    if (!started_ || t < last_ || t - last_ > kMaxGap) {  // first message, restart or long pause
      base_device_ = t;
      base_wall_ = std::isfinite(last_due_) ? std::max(now_s, last_due_) : now_s;
      started_ = true;
    }
    last_ = t;
    last_due_ = base_wall_ + (t - base_device_) / speed_;
    return last_due_;
  }

 private:
  double speed_, wrap_;
  bool started_ = false;
  double unwrap_ = 0, last_ = 0, base_device_ = 0, base_wall_ = 0;
  double last_due_ = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace uwbfuse::pipeline
