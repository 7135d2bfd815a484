// The run owner (server/pipeline/run_controller.h) over a real SQLite store and real runs: a
// simulator paced fast, and a live `jsonl@file:` source of a tag standing still with no truth in
// its recording. A run started through the controller takes the next fixes; stopping a run sets
// its own time only; shutdown ends the current run once; an arrival scores the fixes that follow.
#include <chrono>
#include <cmath>
#include <fstream>
#include <thread>

#include <catch2/catch.hpp>

#include "server/obs/health_json.h"
#include "server/pipeline/live_config.h"
#include "server/pipeline/live_run.h"
#include "server/pipeline/run_controller.h"
#include "server/pipeline/sim_run.h"
#include "store_test_util.h"

using namespace uwbfuse;
using namespace std::chrono_literals;

namespace {

std::int64_t fixes_of(server::store::Store& store, const test::TempDir& dir, std::int64_t run) {
  store.flush();
  return test::RawDb(dir.file("test.db")).scalar("SELECT COUNT(*) FROM fixes WHERE run = " + std::to_string(run));
}

// Polls `pred` every 20 ms for up to 60 s (a guard against hanging, not a timing assertion).
template <class Pred>
bool eventually(Pred pred) {
  for (int i = 0; i < 3000; ++i) {
    if (pred()) return true;
    std::this_thread::sleep_for(20ms);
  }
  return pred();
}

// The value of the one sample of `name` (no labels) in what a Run collected for the registry.
double sample_of(const obs::Samples& s, std::string_view name) {
  const obs::Sample* found = nullptr;
  for (const auto& sample : s.all())
    if (sample.metric->name == name) {
      REQUIRE(found == nullptr);
      found = &sample;
    }
  REQUIRE(found != nullptr);
  return found->value;
}

pipeline::FixSinks store_sinks(server::store::Store& store) {
  pipeline::FixSinks sinks;
  sinks.store = [&store](server::FixRecord&& r) { store.submit(std::move(r)); };
  return sinks;
}

}  // namespace

TEST_CASE("run owner: a started run takes the fixes; stop sets that run's time only; shutdown ends the current one",
          "[pipeline.run_controller]") {
  test::TempDir dir;
  server::store::SqliteStore store(test::options_for(dir));
  pipeline::SimRunOptions options;
  options.speed = 50;
  pipeline::SimRun sim(options);
  std::vector<server::store::ReferencePoint> points;
  for (const auto& p : sim.reference_points()) points.push_back({"P" + std::to_string(points.size() + 1), p});
  const auto point_ids = store.put_reference_points(points);
  pipeline::RunController runs(store, &sim);
  CHECK(runs.current_run() == 0);  // none before begin: nothing was stored yet
  CHECK(store.runs().empty());

  const std::int64_t first = runs.begin("sim", "{}", 1'765'584'000'000);
  CHECK(runs.current_run() == first);
  runs.start(point_ids, store_sinks(store));
  REQUIRE(eventually([&] { return fixes_of(store, dir, first) > 0; }));

  const server::store::RunInfo second = runs.start_run("walk 3", "{}");
  CHECK(runs.current_run() == second.id);
  CHECK_FALSE(second.stopped_ts);
  const auto first_info = store.run(first);
  REQUIRE(first_info->stopped_ts);  // stopped where the second began
  REQUIRE(eventually([&] { return fixes_of(store, dir, second.id) > 0; }));
  const std::int64_t first_count = fixes_of(store, dir, first);
  REQUIRE(eventually([&] { return fixes_of(store, dir, second.id) > 20; }));
  CHECK(fixes_of(store, dir, first) == first_count);  // nothing more went to the first run

  // Stopping the current run sets its time only; the fixes stay with it until another starts.
  const auto stopped = runs.stop_run(second.id);
  REQUIRE(stopped);
  REQUIRE(stopped->stopped_ts);
  CHECK_FALSE(runs.stop_run(second.id));  // already stopped
  CHECK(store.run(first)->stopped_ts == first_info->stopped_ts);
  CHECK(runs.current_run() == second.id);

  const server::store::RunInfo third = runs.start_run("walk 4", "{}");
  CHECK(store.run(second.id)->stopped_ts == stopped->stopped_ts);  // already stopped: kept
  REQUIRE(eventually([&] { return fixes_of(store, dir, third.id) > 0; }));
  runs.shutdown([&store] { store.flush(); });
  CHECK(store.run(third.id)->stopped_ts);  // the current run, ended once
  CHECK(store.run(second.id)->stopped_ts == stopped->stopped_ts);
  CHECK(store.run(first)->stopped_ts == first_info->stopped_ts);
}

TEST_CASE("run owner: the simulation's end ends the current run, and shutdown keeps that time", "[pipeline.run_controller]") {
  test::TempDir dir;
  server::store::SqliteStore store(test::options_for(dir));
  pipeline::SimRunOptions options;
  options.speed = 1e6;  // as fast as it goes
  pipeline::SimRun sim(options);
  pipeline::RunController runs(store, &sim);
  const std::int64_t id = runs.begin("sim", "{}", 1'765'584'000'000);
  std::atomic<std::int64_t> finished{0};
  runs.start({}, store_sinks(store), [&finished](std::int64_t run) { finished = run; });
  REQUIRE(eventually([&] { return finished.load() != 0; }));
  CHECK(finished == id);
  const auto ended = store.run(id)->stopped_ts;
  REQUIRE(ended);
  runs.shutdown([&store] { store.flush(); });
  CHECK(store.run(id)->stopped_ts == ended);
}

TEST_CASE("run owner: an arrival scores the tag's following fixes of its run against the point", "[pipeline.run_controller]") {
  test::TempDir dir;
  server::store::SqliteStore store(test::options_for(dir));
  // The paper's anchors and points (the configuration's); T0 stands 2 cm from P2 and its recording
  // has no truth.
  pipeline::LiveConfig config = pipeline::default_live_config();
  const fusion::Vec3 p2 = config.reference_points.at(1).p;
  const fusion::Vec3 at = p2 + fusion::Vec3(0.02, 0, 0);
  {
    std::ofstream rec(dir.file("still.jsonl"));
    for (int i = 1; i <= 100; ++i)
      for (const auto& a : config.anchors)
        rec << R"({"type":"range","t":)" << 0.1 * i << R"(,"tag":"T0","anchor":")" << a.id << R"(","d":)" << (a.p - at).norm() << "}\n";
  }
  pipeline::SourceConfig source;
  source.name = "rec";
  source.parser = "jsonl";
  source.transport = "file:" + dir.file("still.jsonl");
  config.sources = {source};
  pipeline::check_live_config(config, "test");
  pipeline::LiveRun live(config);
  std::vector<server::store::ReferencePoint> points;
  for (const auto& p : config.reference_points) points.push_back({p.name, p.p});
  const auto point_ids = store.put_reference_points(points);

  pipeline::RunController runs(store, &live);
  const std::int64_t id = runs.begin("live", "{}", 1'765'584'000'000);
  // An arrival of another run (another instance's) is not this pipeline's to apply.
  runs.arrival({1, id + 1, "T0", point_ids.at(0), std::nullopt, 0});
  // Posted before the first range is read: every fix of T0 belongs to P2.
  runs.arrival({2, id, "T0", point_ids.at(1), std::nullopt, 0});
  CHECK(live.geometry_counters().arrivals == 1);
  obs::Samples posted;
  live.collect(posted);  // what /metrics and /health read through the registry
  CHECK(sample_of(posted, "uwbfuse_pipeline_geometry_arrivals_total") == 1);
  runs.start(point_ids, store_sinks(store));
  REQUIRE(eventually([&] { return live.sources_health().at(0).at("state") == "finished"; }));
  runs.shutdown([&store] { store.flush(); });

  REQUIRE(fixes_of(store, dir, id) > 10);
  test::RawDb raw(dir.file("test.db"));
  CHECK(raw.scalar("SELECT COUNT(*) FROM fixes WHERE run = " + std::to_string(id) + " AND ref_point = " +
                   std::to_string(point_ids.at(1))) == fixes_of(store, dir, id));
  bool scored = false;
  for (const auto& s : store.stats(id))
    if (s.ref_point == point_ids.at(1) && s.source == fusion::FixSource::Uwb) {
      scored = true;
      CHECK(s.summary.n > 10);
      CHECK(s.summary.mean < 0.1);  // m: the fixes sit about 2 cm from the point
    }
  CHECK(scored);
}

TEST_CASE("run owner: arrivals waiting for the run's thread are bounded, one per tag; the refused are counted for "
          "/metrics and /health", "[pipeline.run_controller]") {
  pipeline::SimRun sim(pipeline::SimRunOptions{});  // not started: every arrival waits in the mailbox
  for (std::size_t i = 0; i < pipeline::kMaxPendingArrivals; ++i) sim.post_arrival({1, "T" + std::to_string(i), 1});
  sim.post_arrival({1, "T0", 2});     // the same tag again: replaces its waiting arrival
  sim.post_arrival({1, "extra", 1});  // one tag too many: refused
  const pipeline::GeometryCounters g = sim.geometry_counters();
  CHECK(g.arrivals == pipeline::kMaxPendingArrivals + 2);
  CHECK(g.superseded == 1);
  CHECK(g.arrivals_dropped == 1);

  obs::Samples s;
  sim.collect(s);
  CHECK(sample_of(s, "uwbfuse_pipeline_geometry_arrivals_total") == static_cast<double>(g.arrivals));
  CHECK(sample_of(s, "uwbfuse_pipeline_geometry_arrivals_dropped_total") == 1);
  CHECK(sample_of(s, "uwbfuse_pipeline_geometry_superseded_total") == 1);
  nlohmann::json health = nlohmann::json::object();
  obs::put_health(health, s);
  CHECK(health.at("pipeline").at("geometry").at("arrivals") == g.arrivals);
  CHECK(health.at("pipeline").at("geometry").at("arrivals_dropped") == 1);
}
