#include "server/cli/survey_metrics.h"

namespace uwbfuse::cli {

void add_survey_metrics(server::api::RestApi& api, const pipeline::SurveyJob& job) {
  api.add_metrics_provider([&job](server::api::MetricsText& m) {
    const pipeline::SurveyJobCounters c = job.counters();
    m.counter("uwbfuse_survey_ranges_total", "Anchor-to-anchor ranges a live survey collected for its solve.",
              static_cast<double>(c.ranges_collected));
    m.counter("uwbfuse_survey_ranges_dropped_total", "Anchor-to-anchor ranges a live survey did not use, by reason.",
              static_cast<double>(c.ranges_over_cap), {{"reason", "over_cap"}});
    m.counter("uwbfuse_survey_ranges_dropped_total", "Anchor-to-anchor ranges a live survey did not use, by reason.",
              static_cast<double>(c.ranges_rejected), {{"reason", "rejected"}});
    for (const auto& [outcome, n] : {std::pair{"done", c.done}, {"failed", c.failed}, {"cancelled", c.cancelled}})
      m.counter("uwbfuse_survey_jobs_total", "Live surveys finished, by outcome (done, failed, cancelled).",
                static_cast<double>(n), {{"outcome", outcome}});
  });
}

}  // namespace uwbfuse::cli
