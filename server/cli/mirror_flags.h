#pragma once
// `--anchor-plane-side floor|below|above` and `--floor-z M`, the site's mirror policy
// (docs/configuration.md, "anchor_plane_side"), as `serve` and `replay` take them. Header-only:
// the benchmark compiles replay.cpp on its own.
#include <cmath>
#include <optional>
#include <string>

#include "server/cli/args.h"
#include "server/pipeline/tag_settings.h"

namespace uwbfuse::cli {

struct MirrorFlags {
  std::optional<fusion::PlaneSide> anchor_plane_side;
  std::optional<double> floor_z;  // m, the floor's height in the anchors' frame
};

inline MirrorFlags take_mirror_flags(Args& args) {
  MirrorFlags f;
  if (const auto v = args.take("anchor-plane-side")) {
    f.anchor_plane_side = pipeline::parse_plane_side(*v);
    if (!f.anchor_plane_side)
      throw UsageError("--anchor-plane-side takes floor (the floor's side, see --floor-z), below or above (the anchors' "
                       "plane), not \"" + *v + "\"");
  }
  const double floor_z = args.take_double("floor-z", std::nan(""), -pipeline::kMaxHeight, pipeline::kMaxHeight);
  if (!std::isnan(floor_z)) f.floor_z = floor_z;
  return f;
}

}  // namespace uwbfuse::cli
