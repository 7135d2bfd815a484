#include "fusion/engine/range_cycle.h"

#include <algorithm>

namespace uwbfuse::fusion::engine {

void RangeCycle::close(multilateration::Problem& out, double& t_out) {
  out.n = 0;
  for (int i = 0; i < n_; ++i) {
    out.anchor[out.n] = anchor_pos_[i];
    out.d[out.n] = ranges_[i].d;
    ++out.n;
  }
  t_out = t_last_;
  n_ = 0;
}

bool RangeCycle::add(const RangeEpoch& e, std::span<const Vec3> anchors, multilateration::Problem& out,
                     double& t_out) {
  bool closed = false;
  const int complete = std::min(static_cast<int>(anchors.size()), kMaxAnchors);
  for (int k = 0; k < e.n; ++k) {
    const Range& r = e.ranges[k];
    bool repeat = false;
    for (int i = 0; i < n_; ++i) repeat = repeat || ranges_[i].anchor == r.anchor;
    if (n_ > 0 && (repeat || e.t - t_first_ > max_span_ || n_ == kMaxAnchors)) {
      close(out, t_out);
      closed = true;
    }
    if (n_ == 0) t_first_ = e.t;
    t_last_ = e.t;
    anchor_pos_[n_] = anchors[r.anchor];
    ranges_[n_++] = r;
    if (n_ >= complete && !closed) {
      close(out, t_out);
      closed = true;
    }
  }
  return closed;
}

}  // namespace uwbfuse::fusion::engine
