#pragma once
// A live survey's result as GET /api/v1/survey shows it (docs/api.md): the solver's layout put
// into the configured frame (fusion/survey/frame_fit.h) when at least two surveyed anchors are
// configured, each anchor beside its configured position, the pairs with their residuals, and
// the layout an apply would write.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "drivers/measurement.h"
#include "fusion/survey/anchor_survey.h"

namespace uwbfuse::pipeline {

struct SurveyReport {
  nlohmann::json result;                            // "result" of GET /api/v1/survey
  std::vector<drivers::AnchorPosition> layout;      // what an apply writes (empty when !r.ok)
};

// `z_from[k]`: where anchor k's height came from ("request", "configured"; "estimated" is taken
// from the result).
SurveyReport make_survey_report(const std::vector<std::string>& ids, const fusion::survey::SurveyResult& r,
                                const std::vector<std::string>& z_from,
                                const std::vector<drivers::AnchorPosition>& configured);

}  // namespace uwbfuse::pipeline
