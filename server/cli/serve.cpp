// `uwbfuse serve`: the positioning server. With sources (`--config FILE`, `--uwb`, `--imu`) it
// reads the devices live; with none it runs the simulator of the reference experiment.
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/api/rest_api.h"
#include "server/cli/anchor_monitor_metrics.h"
#include "server/cli/args.h"
#include "server/cli/commands.h"
#include "server/cli/defaults.h"
#include "server/cli/mirror_flags.h"
#include "server/cli/serve_delays.h"
#include "server/cli/serve_mqtt.h"
#include "server/cli/serve_storage.h"
#include "server/cli/serve_zones.h"
#include "server/cli/survey_metrics.h"
#include "server/http/http_metrics.h"
#include "server/http/http_server.h"
#include "server/http/tls_context.h"
#include "server/log/logger.h"
#include "server/os/wall_clock.h"
#include "server/pipeline/imu_files.h"
#include "server/pipeline/live_config.h"
#include "server/pipeline/live_run.h"
#include "server/imu/imu_job_metrics.h"
#include "server/imu/imu_jobs.h"
#include "server/pipeline/run_controller.h"
#include "server/pipeline/sim_run.h"
#include "server/pipeline/tag_config_json.h"
#include "server/api/fix_json.h"
#include "server/store/sqlite_db.h"
#include "server/store/store.h"

namespace uwbfuse::cli {
namespace {

constexpr const char* kNoSources =
    "no sources configured: nothing is tracked; add \"sources\" to the configuration file or give --uwb / --imu "
    "PARSER@TRANSPORT (docs/configuration.md)";

// Blocks SIGINT, SIGTERM and SIGHUP in this thread and every thread it starts afterwards, so that
// main alone receives them with sigwait: the first two shut down in order; SIGHUP (a closed
// terminal, or an operator's "reload") must not kill a server that has nothing to reload.
sigset_t block_stop_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  return set;
}

// Removes every `--name VALUE` / `--name=VALUE` from argv (Args takes each option once; sources
// repeat) and returns the values in order.
std::vector<std::string> take_repeated(std::vector<std::string>& argv, const std::string& name) {
  std::vector<std::string> values, rest;
  const std::string flag = "--" + name;
  for (std::size_t i = 0; i < argv.size(); ++i) {
    if (argv[i] == flag) {
      if (i + 1 >= argv.size() || argv[i + 1].rfind("--", 0) == 0) throw UsageError(flag + " needs PARSER@TRANSPORT");
      values.push_back(argv[++i]);
    } else if (argv[i].rfind(flag + "=", 0) == 0) {
      values.push_back(argv[i].substr(flag.size() + 1));
    } else {
      rest.push_back(argv[i]);
    }
  }
  argv = std::move(rest);
  return values;
}

bool has_option(const std::vector<std::string>& argv, const std::string& name) {
  for (const auto& a : argv)
    if (a == "--" + name || a.rfind("--" + name + "=", 0) == 0) return true;
  return false;
}

// The live configuration from --config and --uwb / --imu, or nullopt for the simulator.
std::optional<pipeline::LiveConfig> live_config_from(const std::optional<std::string>& config_path,
                                                     const std::vector<std::string>& uwb,
                                                     const std::vector<std::string>& imu) {
  if (!config_path && uwb.empty() && imu.empty()) return std::nullopt;
  try {
    pipeline::LiveConfig c = config_path ? pipeline::load_live_config(*config_path) : pipeline::default_live_config();
    const auto add = [&c](const std::vector<std::string>& options, pipeline::SourceRole role) {
      int index = 0;
      for (const auto& text : options) {
        // Names like uwb0, uwb1, ... that no file source uses yet.
        pipeline::SourceConfig s;
        for (;; ++index) {
          s = pipeline::parse_source_option(text, role, index);
          bool taken = false;
          for (const auto& other : c.sources) taken = taken || other.name == s.name;
          if (!taken) break;
        }
        c.sources.push_back(s);
        ++index;
      }
    };
    add(uwb, pipeline::SourceRole::Uwb);
    add(imu, pipeline::SourceRole::Imu);
    pipeline::check_live_config(c, config_path ? *config_path : "");
    return c;
  } catch (const pipeline::ConfigError& e) {
    throw UsageError(e.what());
  }
}

// ---- the effective estimator configuration, logged at start and stored with the run ----
struct EstimatorConfigs {
  fusion::TagConfig fallback;                              // every tag not listed
  std::map<std::string, fusion::TagConfig> tags;           // the configured tags, by id
};

// runs.config's "estimator": {"default": {...}, "tags": {"T0": {...}}} (docs/api.md).
nlohmann::json estimator_json(const EstimatorConfigs& e) {
  nlohmann::json tags = nlohmann::json::object();
  for (const auto& [tag, c] : e.tags) tags[tag] = pipeline::tag_config_json(c);
  return {{"default", pipeline::tag_config_json(e.fallback)}, {"tags", tags}};
}

// One line per tag, so an operator's log says what each tag's estimator ran with.
void log_estimator(const EstimatorConfigs& e) {
  log::info("estimator_config", {{"tag", "default"}, {"config", pipeline::tag_config_json(e.fallback).dump()}});
  for (const auto& [tag, c] : e.tags)
    log::info("estimator_config", {{"tag", tag}, {"config", pipeline::tag_config_json(c).dump()}});
}

std::string describe_sources(const pipeline::LiveConfig& c) {
  std::string out;
  for (const auto& s : c.sources) out += (out.empty() ? "" : ", ") + s.name + " " + s.parser + "@" + s.transport;
  return out;
}

// ---- network limits, security and logs (owner: the http layer; docs/http.md lists every flag) ----
struct HttpFlags {
  server::http::HttpServerOptions http;  // host, port and web_root are filled in by run_serve
  bool require_read_token = false;
};

std::vector<std::string> split_commas(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const auto comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (!item.empty()) out.push_back(item);
    if (comma == std::string::npos) return out;
    start = comma + 1;
  }
}

// Each flag wins over the configuration file's "http" field of the same name (`file`), which wins
// over the built-in default; both are checked against the ranges of pipeline/http_config.h.
HttpFlags take_http_flags(Args& args, const pipeline::HttpConfig& file) {
  namespace hs = pipeline::http_settings;
  HttpFlags f;
  auto& o = f.http;
  const auto in_range = [&args, &file](const pipeline::UintSetting& s, std::uint64_t fallback) {
    const std::uint64_t v = args.take_uint(s.flag, file.uint(s).value_or(fallback));
    if (v < s.min || v > s.max)
      throw UsageError("--" + std::string(s.flag) + ": must be " + std::to_string(s.min) + ".." + std::to_string(s.max) +
                       " " + s.unit + ", got " + std::to_string(v));
    return v;
  };
  o.header_limit = in_range(hs::kMaxHeaderBytes, o.header_limit);
  o.body_limit = in_range(hs::kMaxBodyBytes, o.body_limit);
  o.upload_body_limit = in_range(hs::kMaxUploadBytes, o.upload_body_limit);
  o.ws_read_message_limit = in_range(hs::kWsMaxMessageBytes, o.ws_read_message_limit);
  o.read_timeout = std::chrono::seconds(in_range(hs::kReadTimeout, o.read_timeout.count()));
  o.ws_idle_timeout = std::chrono::seconds(in_range(hs::kWsIdleTimeout, o.ws_idle_timeout.count()));
  o.max_connections = in_range(hs::kMaxConnections, o.max_connections);
  o.max_connections_per_address = in_range(hs::kMaxConnectionsPerAddress, o.max_connections_per_address);
  o.rate_limit = args.take_double("rate-limit", file.rate_limit.value_or(o.rate_limit), 0, hs::kMaxRateLimit);
  o.rate_burst = args.take_double("rate-burst", file.rate_burst.value_or(std::max(o.rate_burst, 2 * o.rate_limit)),
                                  hs::kMinRateBurst, hs::kMaxRateBurst);
  o.threads = static_cast<int>(in_range(hs::kIoThreads, static_cast<std::uint64_t>(o.threads)));
  o.rest_workers = in_range(hs::kRestWorkers, o.rest_workers);
  o.rest_queue_limit = in_range(hs::kRestQueue, o.rest_queue_limit);
  if (file.allow_origin) o.allowed_origins = *file.allow_origin;
  if (const auto origins = args.take("allow-origin")) o.allowed_origins = split_commas(*origins);
  f.require_read_token = args.take_flag("require-read-token") || file.require_read_token.value_or(false);
  const std::string level = args.take_or("log-level", file.log_level.value_or("info"));
  const std::string format = args.take_or("log-format", file.log_format.value_or("text"));
  const auto parsed_level = log::parse_level(level);
  const auto parsed_format = log::parse_format(format);
  if (!parsed_level) throw UsageError("--log-level: one of debug, info, warn, error, off; got '" + level + "'");
  if (!parsed_format) throw UsageError("--log-format: text or json; got '" + format + "'");
  log::logger().configure(*parsed_level, *parsed_format);
  // TLS: both files or neither; a certificate or key that cannot be used stops serve here.
  const std::optional<std::string> cert = args.take("tls-cert"), key = args.take("tls-key");
  const std::string cert_file = cert ? *cert : file.tls_cert.value_or(""), key_file = key ? *key : file.tls_key.value_or("");
  if (!cert_file.empty() || !key_file.empty()) {
    try {
      o.tls = server::http::make_tls_context(cert_file, key_file);
    } catch (const server::http::TlsConfigError& e) {
      throw UsageError(e.what());
    }
  }
  return f;
}

// ---- end of the network block ----

}  // namespace

int run_serve(std::vector<std::string> argv) {
  const bool sim_options_given = has_option(argv, "sim") || has_option(argv, "seed") || has_option(argv, "speed");
  const std::vector<std::string> uwb_options = take_repeated(argv, "uwb");
  const std::vector<std::string> imu_options = take_repeated(argv, "imu");
  Args args(std::move(argv));
  const std::optional<std::string> config_path = args.take("config");
  std::optional<pipeline::LiveConfig> live_config = live_config_from(config_path, uwb_options, imu_options);
  // ---- IMU calibration and noise files (docs/configuration.md, docs/imu-calibration.md) ----
  {
    const std::optional<std::string> calib_dir = args.take("calib-dir");
    const std::optional<std::string> noise = args.take("noise");
    if ((calib_dir || noise) && !live_config)
      throw UsageError("--calib-dir and --noise are for live IMU sources (--config, --imu); the simulator's IMU needs neither");
    if (calib_dir) pipeline::set_default_calibration_dir(*live_config, *calib_dir);
    try {
      if (noise) live_config->noise = pipeline::split_file_list(*noise, "--noise");
    } catch (const pipeline::ConfigError& e) {
      throw UsageError(e.what());
    }
  }
  // The site's mirror policy (docs/configuration.md): the flags win over the file's site-level
  // fields; a tag's own "anchor_plane_side" still wins for that tag.
  const MirrorFlags mirror = take_mirror_flags(args);
  const std::optional<std::string> listen_option = args.take("listen");
  const std::optional<std::string> db_option = args.take("db");
  const ListenAddress listen = parse_listen(
      listen_option ? *listen_option : (live_config && live_config->listen ? *live_config->listen : "127.0.0.1:8080"));
  const std::string db_path = db_option ? *db_option : (live_config && live_config->db ? *live_config->db : "data/uwbfuse.db");
  const std::string sim = args.take_or("sim", "paper");
  if (sim != "paper") throw UsageError("--sim: the only scenario is 'paper', got '" + sim + "'");
  pipeline::SimRunOptions sim_options;
  sim_options.scenario.seed = args.take_uint("seed", 1);
  sim_options.speed = args.take_double("speed", 1.0, 0.01, 1e6);
  if (mirror.anchor_plane_side) {
    sim_options.engine.anchor_plane_side = *mirror.anchor_plane_side;
    if (live_config) live_config->anchor_plane_side = *mirror.anchor_plane_side;
  }
  if (mirror.floor_z) {
    sim_options.engine.floor_z = *mirror.floor_z;
    if (live_config) live_config->floor_z = *mirror.floor_z;
  }
  if (live_config && sim_options_given)
    throw UsageError("--sim, --seed and --speed are for the simulator; drop them when sources are given");
  const std::string web_root = args.take_or("web", default_web_root());
  const std::string migrations = args.take_or("migrations", default_migrations_dir());
  HttpFlags http_flags = take_http_flags(args, live_config ? live_config->http : pipeline::HttpConfig{});
  // Storage: retention and a size quota (serve_storage.cpp); the options win over the file's "storage".
  const pipeline::StorageConfig storage =
      take_storage_options(args, live_config ? live_config->storage : pipeline::StorageConfig{});
  const MqttOptions mqtt_options = take_mqtt_options(args, live_config);
  if (const auto shard = args.take("shard")) {
    if (!live_config) throw UsageError("--shard splits live sources' tags between instances: give --config, --uwb or --imu");
    std::string why;
    const auto parsed = pipeline::parse_shard(*shard, &why);
    if (!parsed) throw UsageError("--shard: " + why);
    live_config->shard = *parsed;
  }
  args.finish();
  if (!std::filesystem::exists(std::filesystem::path(web_root) / "index.html"))
    throw std::runtime_error("no dashboard at " + web_root + " (index.html missing): pass --web DIR");

  const sigset_t stop_signals = block_stop_signals();
  const auto started = std::chrono::steady_clock::now();

  server::store::StoreOptions store_options;
  store_options.path = db_path;
  store_options.migrations_dir = migrations;
  store_options.retention = storage.retention;
  store_options.max_db_bytes = storage.max_db_bytes();
  const auto store_owner = server::store::open_store(store_options);
  server::store::Store& store = *store_owner;
  // A full disk at start-up: the site's anchors and points cannot be stored, but the server still
  // starts, serves what is stored and tracks; health says what was not stored.
  std::vector<std::string> setup_not_stored;
  // `route`: where the stored ones can be read (GET /api/v1/<route>).
  auto store_setup = [&](const char* what, const char* route, const std::function<void()>& write) {
    try {
      write();
    } catch (const std::exception& e) {
      if (!server::store::is_full_or_io(e)) throw;
      setup_not_stored.push_back(std::string(what) + " could not be stored (" + e.what() +
                                 "): the engine uses them, GET /api/v1/" + route +
                                 " shows the stored ones; free disk space and restart to store them");
      std::printf("warning: %s\n", setup_not_stored.back().c_str());
      std::fflush(stdout);
    }
  };

  // The live survey (POST /api/v1/survey), fed anchor ranges by the run's fusion thread: made
  // before the runs so that it outlives their threads.
  pipeline::SurveyJob survey;
  // The IMU tools' jobs (POST /api/v1/imu/...): one thread of their own, made before the API.
  imu::ImuJobs imu_jobs;
  // Exactly one of these runs: the simulator, or the live sources; `run` is whichever it is.
  std::unique_ptr<pipeline::SimRun> sim_run;
  std::unique_ptr<pipeline::LiveRun> live_run;
  pipeline::Run* run = nullptr;
  std::vector<server::store::ReferencePoint> points;
  nlohmann::json config;
  EstimatorConfigs estimator;
  std::string run_name;
  if (live_config) {
    try {
      live_run = std::make_unique<pipeline::LiveRun>(*live_config);
    } catch (const pipeline::ConfigError& e) {
      throw UsageError(e.what());
    }
    store_setup("anchors", "anchors", [&] { store.put_anchors(live_config->anchors, "serve start (configuration)"); });
    for (const auto& p : live_config->reference_points) points.push_back({p.name, p.p});
    config = pipeline::to_json(*live_config);
    estimator = {live_run->engine_config(), live_run->tag_configs()};
    run_name = "live " + describe_sources(*live_config);
    run = live_run.get();
  } else {
    sim_run = std::make_unique<pipeline::SimRun>(sim_options);
    store_setup("anchors", "anchors", [&] { store.put_anchors(sim_run->anchors(), "serve start (simulator)"); });
    for (const auto& p : sim_run->reference_points()) points.push_back({"P" + std::to_string(points.size() + 1), p});
    config = {{"sim", sim}, {"seed", sim_options.scenario.seed}, {"speed", sim_options.speed}};
    estimator = {sim_options.engine, {}};
    run_name = "sim " + sim + " seed " + std::to_string(sim_options.scenario.seed);
    run = sim_run.get();
  }
  config["estimator"] = estimator_json(estimator);
  std::vector<std::int64_t> point_ids;
  for (std::size_t i = 0; i < points.size(); ++i) point_ids.push_back(static_cast<std::int64_t>(i + 1));  // as stored
  store_setup("reference points", "reference-points", [&] { point_ids = store.put_reference_points(points); });
  // The antenna delays: the file's, overlaid by the database's (serve_delays.h).
  ServeDelays delays(store, live_config ? live_config->antenna_delays : pipeline::AntennaDelays{});
  run->post_antenna_delays(delays.initial());
  delays.attach({[run](pipeline::AntennaDelays d) { run->post_antenna_delays(std::move(d)); }, &run->tag_delay_job()});
  if (!delays.initial().empty()) config["antenna_delays"] = pipeline::to_json(delays.initial());
  // The one owner of the runs: which stored run the fixes and measurements go to (POST
  // /api/v1/runs changes it), health's `run`, the default of /stats. The first run begins once
  // the port is bound (below): a serve that cannot start leaves no empty run.
  pipeline::RunController runs(store, run);
  run->set_survey_job(&survey);

  std::unique_ptr<server::http::HttpServer> http;
  std::unique_ptr<server::mqtt::Publisher> mqtt =
      make_mqtt(mqtt_options, [run]() { return run->sources_health(); });
  const auto zone_detector = make_zone_detector(store, http, mqtt.get());

  auto health = [&]() {
    nlohmann::json h;
    h["status"] = "ok";
    h["version"] = UWBFUSE_VERSION;
    h["uptime_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    // The server's wall clock, so a client can put its own clock beside the fixes' ts.
    h["now_ts"] = server::os::wall_clock_ms();
    // The run fixes go to now (POST /api/v1/runs changes it); null in the instant before the first.
    h["run"] = nullptr;
    if (const std::int64_t id = runs.current_run(); id != 0) {
      // stopped_ts: a finished simulation or a stopped run is not live, whatever the stream does.
      std::optional<server::store::RunInfo> r;
      try {
        r = store.run(id);
      } catch (const server::store::StoreUnavailable&) {
        // The database is down: health still answers, and its storage block says why.
      }
      if (r)
        h["run"] = {{"id", r->id}, {"name", r->name}, {"started_ts", r->started_ts},
                    {"stopped_ts", r->stopped_ts ? nlohmann::json(*r->stopped_ts) : nlohmann::json(nullptr)}};
      else h["run"] = {{"id", id}, {"name", run_name}, {"started_ts", nullptr}, {"stopped_ts", nullptr}};  // held back by a full disk, or unreachable
    }
    std::vector<std::string> reasons = setup_not_stored;  // why the status is degraded, each with what to do
    h["sources"] = run->sources_health();
    if (live_run) {
      h["pipeline"] = live_run->pipeline_health();
      // A site file without devices (a survey's output, say) serves its anchors and history, but
      // tracks nothing: not "ok".
      if (live_run->config().sources.empty()) reasons.push_back(kNoSources);
    }
    for (auto& r : run->degraded_reasons()) reasons.push_back(std::move(r));
    // What the fusion thread applies now (GET /api/v1/antenna-delays: what was last set).
    h["antenna_delays"] = pipeline::to_json(run->antenna_delays());
    // The moved-anchor alarm (docs/commissioning.md) degrades the status like a full disk does.
    const pipeline::AnchorMonitorSnapshot monitor = run->anchor_monitor();
    h["anchor_monitor"] = pipeline::anchor_monitor_health(monitor);
    if (monitor.status.alarm.active) reasons.push_back(pipeline::moved_anchor_alarm_text(monitor));
    if (mqtt) {
      h["mqtt"] = mqtt_health(*mqtt);
      if (const auto& m = h["mqtt"]; !m["connected"].get<bool>())
        reasons.push_back("not connected to the MQTT broker" +
                          (m["last_error"].is_null() ? "" : " (" + m["last_error"].get<std::string>() + ")") +
                          ": fixes are stored but not published; check the broker given to --mqtt");
    }
    if (!reasons.empty()) {
      h["status"] = "degraded";
      h["reason"] = reasons.front();
      h["reasons"] = reasons;
    }
    h["survey"] = survey.health();
    return h;
  };
  server::api::RestApi api(store, health, {.require_read_token = http_flags.require_read_token});
  api.set_survey(&survey);
  api.set_imu_jobs(&imu_jobs);
  api.registry().add([&imu_jobs](obs::Samples& m) { imu::collect_imu_jobs(imu_jobs, m); });
  // Runs started and stopped over REST, and arrivals, go through the run owner.
  api.set_run_control(&runs);
  // An admin's anchor or reference-point edit reaches the running engines (the store is written
  // first; the run's thread switches at its next loop, see server/pipeline/geometry_mailbox.h).
  api.set_anchors_listener([run](const std::vector<drivers::AnchorPosition>& anchors) { run->post_anchors(anchors); });
  api.set_reference_points_listener([run](const std::vector<server::store::StoredReferencePoint>& stored) {
    std::vector<pipeline::ReferencePointRef> refs;
    for (const auto& p : stored) refs.push_back({p.id, p.point.p});
    run->post_reference_points(std::move(refs));
  });

  server::http::HttpServerOptions http_options = http_flags.http;
  http_options.host = listen.host;
  http_options.port = listen.port;
  http_options.web_root = web_root;
  http = std::make_unique<server::http::HttpServer>(http_options,
                                              [&api](const server::HttpRequest& r) { return api.handle(r); });
  http->set_stream_authorizer([&api](const server::HttpRequest& r) { return api.authorize_stream(r); });
  http->set_stream_token_check([&api] { return api.stream_token_ids(); });
  api.registry().add([&http](obs::Samples& m) { server::http::collect_http(*http, m); });
  api.set_antenna_delay_control(&delays);
  delays.add_metrics(api);
  add_anchor_monitor_metrics(api, [run]() { return run->anchor_monitor(); });
  api.registry().add([run](obs::Samples& m) { run->collect(m); });
  add_survey_metrics(api, survey);
  if (mqtt) api.registry().add([&mqtt](obs::Samples& m) { collect_mqtt(*mqtt, m); });
  api.set_tracking_provider([&]() {
    return pipeline::tracking_json(run->tracking(), server::os::wall_clock_ms());
  });
  wire_zones(api, *zone_detector);
  const std::uint16_t port = http->start();
  const std::int64_t run_id = runs.begin(run_name, config.dump(), server::os::wall_clock_ms());
  const char* scheme = http_options.tls ? "https" : "http";
  if (mqtt) start_mqtt(*mqtt, port, std::string(scheme) + "://" + listen.host + ":" + std::to_string(port));
  // The first line is the one scripts (and the tests) read the port from.
  std::printf("listening on %s://%s:%u\n", scheme, listen.host.c_str(), port);
  if (live_run)
    std::printf("uwbfuse %s: dashboard at %s://%s:%u/, database %s, run %lld (%s); source states at "
                "%s://%s:%u/api/v1/health\n",
                UWBFUSE_VERSION, scheme, listen.host.c_str(), port, store.path().c_str(), static_cast<long long>(run_id),
                run_name.c_str(), scheme, listen.host.c_str(), port);
  else
    std::printf("uwbfuse %s: dashboard at %s://%s:%u/, database %s, run %lld (%s, %gx real time)\n",
                UWBFUSE_VERSION, scheme, listen.host.c_str(), port, store.path().c_str(), static_cast<long long>(run_id),
                run_name.c_str(), sim_options.speed);
  if (live_run && live_run->config().sources.empty()) std::printf("note: %s\n", kNoSources);
  std::fflush(stdout);
  log_estimator(estimator);

  pipeline::FixSinks sinks;
  sinks.store = [&store](server::FixRecord&& r) { store.submit(std::move(r)); };
  sinks.publish = [&http, &mqtt](const server::FixRecord& r) {
    auto message = std::make_shared<const std::string>(server::api::fix_message(r));
    if (mqtt) mqtt->publish_fix(r.tag, *message);
    http->publish(r.tag, fusion::to_string(r.source), std::move(message));
  };
  sinks.observe = [&zone_detector](const server::FixRecord& r) { zone_detector->on_fix(r); };
  if (mqtt && mqtt_options.provisional_fixes)
    sinks.preview = [&mqtt](const server::FixRecord& r) { mqtt->publish_fix(r.tag, server::api::fix_message(r)); };
  runs.start(point_ids, std::move(sinks), [](std::int64_t id) {
    std::printf("simulated run %lld finished; still serving (Ctrl-C to stop)\n", static_cast<long long>(id));
    std::fflush(stdout);
  });

  int sig = 0;
  for (;;) {
    sigwait(&stop_signals, &sig);
    if (sig != SIGHUP) break;
    std::printf("SIGHUP: ignored; serve reads its configuration and options only at start (restart it to "
                "apply changes) and logs to stdout/stderr, which it keeps; SIGINT or SIGTERM stop it\n");
    std::fflush(stdout);
  }
  std::printf("%s: stopping inputs, flushing fixes to %s, closing clients\n",
              sig == SIGINT ? "SIGINT" : "SIGTERM", store.path().c_str());
  std::fflush(stdout);
  // Once: a run already stopped (the simulator finished, a REST stop) keeps its time.
  runs.shutdown([&store] { store.flush(); });
  if (mqtt) mqtt->stop();
  http->stop();
  store.close();
  const auto c = store.counters();
  if (c.state == "gone") {
    // The rows went into a file that no longer has a name: none of them is stored.
    std::printf("stopped: nothing stored: %s\n", c.alarm.c_str());
    return 0;
  }
  // Only what was committed counts as stored; what a full disk cost is said beside it.
  std::printf("stopped: %llu fixes and %llu measurements stored",
              static_cast<unsigned long long>(c.written_fixes),
              static_cast<unsigned long long>(c.written_measurements));
  if (c.dropped_rows > 0)
    std::printf("; %llu rows not stored (%llu while the disk was full)", static_cast<unsigned long long>(c.dropped_rows),
                static_cast<unsigned long long>(c.dropped_while_full));
  if (c.pending_run_writes > 0) std::printf("; the run's start or end could not be stored (%s)", c.last_error.c_str());
  std::printf("\n");
  return 0;
}

}  // namespace uwbfuse::cli
