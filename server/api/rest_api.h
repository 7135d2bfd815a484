#pragma once
// The REST handlers of docs/api.md over the store: a pure request -> response function. The
// network layer (server/http) owns sockets, limits and timeouts; this owns meaning, validation and
// who may do what (docs/security.md).
#include <atomic>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "drivers/measurement.h"
#include "server/api/antenna_delay_control.h"
#include "server/api/api_tokens.h"
#include "server/api/imu_job_control.h"
#include "server/api/run_control.h"
#include "server/api/survey_control.h"
#include "server/http/rest_types.h"
#include "server/obs/registry.h"
#include "server/store/store.h"
#include "server/zones/zone.h"

namespace uwbfuse::server::api {

struct RestApiOptions {
  // false: GET/HEAD need no token (the dashboard works out of the box on loopback); true: they
  // need a `read` (or `admin`) token. Mutating requests always need `admin`.
  bool require_read_token = false;
};

// One route as documented in the OpenAPI document: method and path template.
struct RouteInfo {
  std::string method;   // "GET", "POST", ...
  std::string path;     // "/api/v1/runs/{id}/stop"
};

class RestApi {
 public:
  // `health_provider` returns the process part of /api/v1/health (status, version, uptime_s, run,
  // sources, websocket); the storage counters are merged in here.
  RestApi(store::Store& store, std::function<nlohmann::json()> health_provider, RestApiOptions options = {});

  // Never throws: internal failures become 500 with the error JSON. Thread-safe.
  HttpResponse handle(const HttpRequest& req);

  // ---- for the network layer (WebSocket upgrade) ----
  // The role of a token (from a bearer header or ?token=), nullopt if unknown or revoked.
  std::optional<Role> authenticate(std::string_view token) { return auth_.authenticate(token); }
  // The verdict on a WebSocket upgrade (a read): allowed, with the token it used, or the 401/403
  // error response. Reads `authorization` and the `token` query parameter of `req`.
  StreamGrant authorize_stream(const HttpRequest& req);
  // The ids of the tokens an open stream may still run on (active, role allows reading); a stream
  // opened on any other token is to be closed (docs/security.md, "Revoking a token").
  std::vector<std::int64_t> stream_token_ids() { return auth_.active_token_ids(Role::read); }
  bool require_read_token() const { return opt_.require_read_token; }

  // ---- for the pipeline (all called on the request's thread, after the store was written) ----
  // After PUT /api/v1/anchors stored a new set.
  void set_anchors_listener(std::function<void(const std::vector<drivers::AnchorPosition>&)> listener) {
    anchors_listener_ = std::move(listener);
  }
  // After any reference-point create/update/delete: the whole set, in path order.
  void set_reference_points_listener(std::function<void(const std::vector<store::StoredReferencePoint>&)> l) {
    points_listener_ = std::move(l);
  }
  // The run owner (run_control.h): the current run (the default of /api/v1/stats), POST
  // /api/v1/runs and .../stop, and the arrivals handed to the pipeline. Not owned; must outlive
  // the API. Without one, starting and stopping runs answer 503 and the current run is the
  // store's latest.
  void set_run_control(RunControl* runs) { runs_ = runs; }
  // After PUT /api/v1/zones stored a new set: the zone detector switches to it (and reports the
  // exits it causes) before the PUT is answered.
  void set_zones_listener(std::function<void(const zones::ZoneSet&)> l) { zones_listener_ = std::move(l); }
  // The tags inside each zone now, by zone id (GET /api/v1/zones "occupants"); without one, every
  // zone lists none.
  using ZoneOccupants = std::map<std::string, std::vector<std::string>>;
  void set_zone_occupants(std::function<ZoneOccupants()> p) { zone_occupants_ = std::move(p); }
  // The live survey behind /api/v1/survey (not owned; must outlive the API). Without one those
  // routes answer 503.
  void set_survey(SurveyControl* survey) { survey_ = survey; }
  // The antenna delays and their live calibration (antenna_delay_control.h); without one those
  // routes answer 503. Must outlive the API.
  void set_antenna_delay_control(AntennaDelayControl* control) { delays_ = control; }
  // The IMU jobs behind /api/v1/imu (imu_job_control.h); without them those routes answer 503.
  // Must outlive the API.
  void set_imu_jobs(ImuJobControl* jobs) { imu_jobs_ = jobs; }
  // The body of GET /api/v1/tracking (the run's tag and anchor lists; tracking_report.h). Called
  // on a REST worker; must not block. Without one that route answers 503.
  void set_tracking_provider(std::function<nlohmann::json()> provider) { tracking_provider_ = std::move(provider); }
  // The counters and gauges /metrics and the numbers of /health are rendered from (server/obs):
  // the store's and the API's own are registered here; every other layer registers its own.
  obs::Registry& registry() { return registry_; }

  // Every (method, path template) handle() answers (HEAD is implied by GET). For the OpenAPI test.
  static std::vector<RouteInfo> routes();

 private:
  using Handler = HttpResponse (RestApi::*)(const HttpRequest&, std::int64_t path_id);
  struct Route;
  static const std::vector<Route>& route_table();

  HttpResponse dispatch(const HttpRequest& req);
  // `token_id`, when given, receives the id of the accepted token (0 when none was sent).
  std::optional<HttpResponse> authorize(const HttpRequest& req, std::optional<Role> needed,
                                        std::int64_t* token_id = nullptr);

  HttpResponse health(const HttpRequest& req, std::int64_t);
  HttpResponse tracking(const HttpRequest& req, std::int64_t);
  HttpResponse get_anchors(const HttpRequest& req, std::int64_t);
  HttpResponse put_anchors(const HttpRequest& req, std::int64_t);
  HttpResponse list_anchor_versions(const HttpRequest& req, std::int64_t);
  HttpResponse restore_anchor_version(const HttpRequest& req, std::int64_t id);
  HttpResponse get_survey(const HttpRequest& req, std::int64_t);
  HttpResponse start_survey(const HttpRequest& req, std::int64_t);
  HttpResponse cancel_survey(const HttpRequest& req, std::int64_t);
  HttpResponse apply_survey(const HttpRequest& req, std::int64_t);
  // Stores `anchors` (keeping the layout they replace as a version, `reason`), hands them to the
  // pipeline, and answers the stored set with the kept version's id.
  HttpResponse replace_anchors(const std::vector<drivers::AnchorPosition>& anchors, const std::string& reason);
  HttpResponse list_reference_points(const HttpRequest& req, std::int64_t);
  HttpResponse create_reference_point(const HttpRequest& req, std::int64_t);
  HttpResponse get_reference_point(const HttpRequest& req, std::int64_t id);
  HttpResponse put_reference_point(const HttpRequest& req, std::int64_t id);
  HttpResponse delete_reference_point(const HttpRequest& req, std::int64_t id);
  HttpResponse tags(const HttpRequest& req, std::int64_t);
  HttpResponse fixes(const HttpRequest& req, std::int64_t);
  HttpResponse fixes_csv(const HttpRequest& req, std::int64_t);
  HttpResponse stats(const HttpRequest& req, std::int64_t);
  HttpResponse runs(const HttpRequest& req, std::int64_t);
  HttpResponse start_run(const HttpRequest& req, std::int64_t);
  HttpResponse get_run(const HttpRequest& req, std::int64_t id);
  HttpResponse stop_run(const HttpRequest& req, std::int64_t id);
  HttpResponse list_arrivals(const HttpRequest& req, std::int64_t id);
  HttpResponse add_arrival(const HttpRequest& req, std::int64_t id);
  HttpResponse get_antenna_delays(const HttpRequest& req, std::int64_t);
  HttpResponse put_antenna_delays(const HttpRequest& req, std::int64_t);
  HttpResponse get_tag_delay(const HttpRequest& req, std::int64_t);
  HttpResponse start_tag_delay(const HttpRequest& req, std::int64_t);
  HttpResponse apply_tag_delay(const HttpRequest& req, std::int64_t);
  HttpResponse start_imu_calibration(const HttpRequest& req, std::int64_t);
  HttpResponse start_imu_allan(const HttpRequest& req, std::int64_t);
  HttpResponse get_imu_job(const HttpRequest& req, std::int64_t id);
  HttpResponse get_zones(const HttpRequest& req, std::int64_t);
  HttpResponse put_zones(const HttpRequest& req, std::int64_t);
  HttpResponse zone_events(const HttpRequest& req, std::int64_t);
  HttpResponse zone_events_csv(const HttpRequest& req, std::int64_t);
  nlohmann::json zones_json(const zones::ZoneSet& set);
  HttpResponse get_floorplan(const HttpRequest& req, std::int64_t);
  HttpResponse put_floorplan(const HttpRequest& req, std::int64_t);
  HttpResponse get_floorplan_placement(const HttpRequest& req, std::int64_t);
  HttpResponse put_floorplan_placement(const HttpRequest& req, std::int64_t);
  HttpResponse openapi(const HttpRequest& req, std::int64_t);
  HttpResponse metrics(const HttpRequest& req, std::int64_t);
  void register_metrics();
  void notify_points();
  // The run fixes go to now (run_control.h), or nothing before the first.
  std::optional<std::int64_t> current_run();

  store::Store& store_;
  std::function<nlohmann::json()> health_provider_;
  std::function<nlohmann::json()> tracking_provider_;
  RestApiOptions opt_;
  Auth auth_;
  std::function<void(const std::vector<drivers::AnchorPosition>&)> anchors_listener_;
  std::function<void(const std::vector<store::StoredReferencePoint>&)> points_listener_;
  std::function<void(const zones::ZoneSet&)> zones_listener_;
  std::function<ZoneOccupants()> zone_occupants_;
  obs::Registry registry_;
  SurveyControl* survey_ = nullptr;
  AntennaDelayControl* delays_ = nullptr;
  ImuJobControl* imu_jobs_ = nullptr;
  RunControl* runs_ = nullptr;
  // Answers by status class (index status / 100, 1..5) and auth refusals, for /metrics.
  obs::Counter responses_[6];
  obs::Counter unauthorized_, forbidden_;
};

// {"error":{"code":code,"message":message}} with the given status.
HttpResponse error_response(unsigned status, const std::string& code, const std::string& message);

// The OpenAPI 3 document (server/api/openapi.json, embedded at build time).
std::string_view openapi_document();

}  // namespace uwbfuse::server::api
