#pragma once
// The live survey's families in /metrics (docs/api.md, "GET /metrics").
#include "server/api/rest_api.h"
#include "server/pipeline/survey_job.h"

namespace uwbfuse::cli {

void add_survey_metrics(server::api::RestApi& api, const pipeline::SurveyJob& job);

}  // namespace uwbfuse::cli
