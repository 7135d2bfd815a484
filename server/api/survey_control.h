#pragma once
// What the REST handlers of /api/v1/survey ask of the live survey (server/pipeline/survey_job.h
// implements it; the api library does not link the pipeline). All calls from request threads.
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "drivers/measurement.h"

namespace uwbfuse::server::api {

struct SurveyRequest {
  double duration_s = 60.0;                          // s, on the measurement clock
  std::map<std::string, double> heights;             // m, known z per anchor id (win over `configured`)
  bool bias = true;                                  // estimate a common range bias
  std::vector<drivers::AnchorPosition> configured;   // the layout in use when the survey starts
};

// The layout an apply writes, or why there is none.
struct SurveyApply {
  std::vector<drivers::AnchorPosition> anchors;      // m, in the configured frame when it was fitted
  std::string refused;                               // non-empty: the 409 message
};

class SurveyControl {
 public:
  virtual ~SurveyControl() = default;
  // false when a survey is already collecting or solving.
  virtual bool start(SurveyRequest request) = 0;
  // GET /api/v1/survey's body (docs/api.md).
  virtual nlohmann::json status() const = 0;
  // false when none is collecting or solving.
  virtual bool cancel() = 0;
  // The surveyed layout to write, once: refused without a successful result, after it was applied,
  // or when `current` (the stored anchors now) is not the layout the survey began with.
  virtual SurveyApply take_apply(const std::vector<drivers::AnchorPosition>& current) = 0;
};

}  // namespace uwbfuse::server::api
