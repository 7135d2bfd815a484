#include "server/cli/survey_metrics.h"

namespace uwbfuse::cli {

void add_survey_metrics(server::api::RestApi& api, const pipeline::SurveyJob& job) {
  api.registry().add([&job](obs::Samples& m) {
    static constexpr obs::Metric kRanges =
        obs::counter("uwbfuse_survey_ranges_total", "Anchor-to-anchor ranges a live survey collected for its solve.");
    static constexpr obs::Metric kDropped = obs::counter("uwbfuse_survey_ranges_dropped_total",
                                                         "Anchor-to-anchor ranges a live survey did not use, by reason.");
    static constexpr obs::Metric kJobs =
        obs::counter("uwbfuse_survey_jobs_total", "Live surveys finished, by outcome (done, failed, cancelled).");
    const pipeline::SurveyJobCounters c = job.counters();
    m.add(kRanges, c.ranges_collected);
    m.add(kDropped, c.ranges_over_cap, {{"reason", "over_cap"}});
    m.add(kDropped, c.ranges_rejected, {{"reason", "rejected"}});
    for (const auto& [outcome, n] : {std::pair{"done", c.done}, {"failed", c.failed}, {"cancelled", c.cancelled}})
      m.add(kJobs, n, {{"outcome", outcome}});
  });
}

}  // namespace uwbfuse::cli
