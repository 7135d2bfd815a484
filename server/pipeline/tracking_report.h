#pragma once
// The tag and anchor lists as the server shows them (GET /api/v1/tracking, docs/api.md): a copy of
// the fusion stage's tallies taken on the fusion thread, so the REST workers read it without
// touching the engines.
#include <chrono>
#include <cstdint>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "server/pipeline/fusion_stage.h"

namespace uwbfuse::pipeline {

struct TrackingSnapshot {
  struct Tag {
    TagTracking t;
    std::int64_t last_ts = 0;  // epoch ms when its range count last grew (0: never)
  };
  struct Anchor {
    AnchorTracking a;
    std::int64_t last_ts = 0;
  };
  std::vector<Tag> tags;
  std::vector<Anchor> anchors;
  std::int64_t taken_ts = 0;  // epoch ms (0: never taken)
};

// The lists never grow past this many tags (the rest are counted in tags_omitted).
inline constexpr std::size_t kMaxTrackedTags = 1000;

// `stage` now (`now_ms`, epoch ms); an entry whose range count stands still keeps `previous`'s
// last_ts, so "last seen" is when its ranges last arrived, to the publishing period.
TrackingSnapshot snapshot_tracking(const FusionStage& stage, const TrackingSnapshot& previous, std::int64_t now_ms);

// How often the run threads take a snapshot (and so the resolution of last_ts).
inline constexpr std::chrono::milliseconds kTrackingPeriod{100};

// GET /api/v1/tracking's body; `now_ms` is the server's wall clock as the answer is made.
nlohmann::json tracking_json(const TrackingSnapshot& s, std::int64_t now_ms);

}  // namespace uwbfuse::pipeline
