#pragma once
// Which reference point each tag stands on, from the truth stream (simulator or recording) or an
// operator's arrival (POST /api/v1/runs/{id}/arrivals, live hardware), so every fix made there is
// scored against that point: the paper's per-point error table.
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "drivers/measurement.h"

namespace uwbfuse::pipeline {

struct ReferencePointRef {
  std::int64_t id = -1;  // reference_points.id
  fusion::Vec3 p = fusion::Vec3::Zero();
};

struct PointAssignment {
  std::int64_t ref_point = -1;
  double err = std::numeric_limits<double>::quiet_NaN();  // horizontal distance to the point, m
};

class ReferenceTracker {
 public:
  // A tag is "at" a point while its true position is within `radius` (m) of it and did not move
  // more than `still` (m) since the previous truth sample: the scorer's definition of a stop.
  explicit ReferenceTracker(std::vector<ReferencePointRef> points, double radius = 0.005,
                            double still = 0.001);

  void on_truth(const drivers::TruthPosition& truth);
  // An operator says `tag` now stands on point `id` (of stored run `run`): the tag's fixes of that
  // run are scored against it until its next arrival or truth sample (the truth wins where there
  // is one). False, and nothing changes, when `id` is not one of the points.
  bool arrive(const std::string& tag, std::int64_t id, std::int64_t run);
  // A new set of points (an admin edited them during the run). A tag standing on a point that
  // moved or went away is on none until its next truth sample.
  void set_points(std::vector<ReferencePointRef> points);
  // The point the tag stood on at its latest truth sample or arrival, and the fix's error to it;
  // an arrival counts only for fixes of its own run (`run`: the run the fix goes to).
  PointAssignment assign(const std::string& tag, const fusion::Vec3& fix_position, std::int64_t run) const;

 private:
  struct TagTruth {
    fusion::Vec3 last = fusion::Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    std::int64_t at = -1;
    fusion::Vec3 at_p = fusion::Vec3::Zero();
    std::int64_t arrival_run = 0;  // 0: `at` comes from the truth, which holds in every run
  };
  std::vector<ReferencePointRef> points_;
  double radius_, still_;
  std::map<std::string, TagTruth, std::less<>> tags_;
};

}  // namespace uwbfuse::pipeline
