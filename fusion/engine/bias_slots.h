#pragma once
// Which state slot holds which anchor's range bias: slots are given to anchors in the order the
// tag first ranges them, up to kMaxAnchors; an anchor beyond that has no bias state (its ranges
// carry only the common offset c).
#include <array>

#include "fusion/types/measurements.h"

namespace uwbfuse::fusion::engine {

class BiasSlots {
 public:
  static constexpr int kNone = -1;

  // The anchor's slot; `fresh` (out) is true when the slot was just given.
  int slot_for(int anchor, bool& fresh) {
    fresh = false;
    for (int k = 0; k < n_; ++k)
      if (anchor_[k] == anchor) return k;
    if (n_ == kMaxAnchors) return kNone;
    anchor_[n_] = anchor;
    fresh = true;
    return n_++;
  }
  int slot_of(int anchor) const {
    for (int k = 0; k < n_; ++k)
      if (anchor_[k] == anchor) return k;
    return kNone;
  }
  int anchor_in(int slot) const { return anchor_[slot]; }
  int size() const { return n_; }

 private:
  std::array<int, kMaxAnchors> anchor_{};
  int n_ = 0;
};

}  // namespace uwbfuse::fusion::engine
