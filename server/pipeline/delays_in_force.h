#pragma once
// The antenna delays the fusion thread applies, for the request threads to read (health): the
// fusion thread hands a posted set to its stage and publishes it here in one step.
#include <mutex>
#include <optional>

#include "server/pipeline/antenna_delays.h"
#include "server/pipeline/fusion_stage.h"

namespace uwbfuse::pipeline {

class DelaysInForce {
 public:
  // The fusion thread: a posted set (if any) into `stage`, then published.
  void apply(FusionStage& stage, std::optional<AntennaDelays>& posted) {
    if (!posted) return;
    stage.set_antenna_delays(*posted);
    std::lock_guard lock(mu_);
    delays_ = std::move(*posted);
  }
  AntennaDelays get() const {
    std::lock_guard lock(mu_);
    return delays_;
  }

 private:
  mutable std::mutex mu_;
  AntennaDelays delays_;
};

}  // namespace uwbfuse::pipeline
