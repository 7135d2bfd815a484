// GET /metrics (Prometheus text 0.0.4): every registered layer's counters and gauges (server/obs),
// the store's and the API's own first. GET /api/v1/openapi.json: the embedded document.
#include "server/api/rest_api.h"
#include "server/api/rest_util.h"
#include "server/obs/prometheus_text.h"
#include "server/store/store_metrics.h"

namespace uwbfuse::server::api {
namespace {

constexpr obs::Metric kResponses = obs::counter("uwbfuse_api_responses_total", "REST answers by status class.");
constexpr obs::Metric kAuthRefused = obs::counter(
    "uwbfuse_api_auth_refused_total", "Requests refused for a missing or invalid token (401) or a role too low (403).");

}  // namespace

void RestApi::register_metrics() {
  registry_.add([this](obs::Samples& s) { store::collect_store(store_.counters(), s); });
  static constexpr const char* kClasses[] = {"", "1xx", "2xx", "3xx", "4xx", "5xx"};
  for (int i = 1; i <= 5; ++i) registry_.add(kResponses, responses_[i], {{"code", kClasses[i]}});
  registry_.add(kAuthRefused, unauthorized_, {{"status", "401"}});
  registry_.add(kAuthRefused, forbidden_, {{"status", "403"}});
}

HttpResponse RestApi::openapi(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  HttpResponse r;
  r.body = std::string(openapi_document());
  return r;
}

HttpResponse RestApi::metrics(const HttpRequest& req, std::int64_t) {
  if (auto e = check_known_params(req, {})) return bad_parameter(*e);
  HttpResponse r;
  r.content_type = obs::kPrometheusContentType;
  r.body = obs::prometheus_text(registry_.snapshot());
  return r;
}

}  // namespace uwbfuse::server::api
