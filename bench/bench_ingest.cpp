// ingest_measurements_per_s (the maximum sustained ingest with fusion, on one core): the
// live pipeline of `uwbfuse serve` as fast as it goes, every thread of it pinned to ONE core.
// A `jsonl@file:` source (its reader waits for room, so nothing is dropped and the rate is the
// pipeline's own) -> the bounded queue -> the reorder buffer -> FusionStage -> FixFanout ->
// the real Store on a SQLite file (every fix and every raw measurement, as serve records them),
// each fix also serialised as its WebSocket message (no clients: fan-out is the load test's).
// The recordings are the simulated paper run for seeds 1..3; the clock runs from start() until
// every fix and measurement is committed. Also reports the fixes/s of the same runs.
#include <sched.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "bench/bench_recording.h"
#include "bench/bench_registry.h"
#include "drivers/recording/jsonl_reader.h"
#include "server/pipeline/live_config.h"
#include "server/pipeline/live_run.h"
#include "server/api/fix_json.h"
#include "server/store/sqlite_store.h"

namespace {

using namespace uwbfuse;
namespace fs = std::filesystem;

// Pins the calling thread, and so every thread it creates from now on, to the core it is on.
class OneCore {
 public:
  OneCore() {
    if (sched_getaffinity(0, sizeof saved_, &saved_) != 0) throw std::runtime_error("sched_getaffinity failed");
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(sched_getcpu(), &one);
    if (sched_setaffinity(0, sizeof one, &one) != 0) throw std::runtime_error("sched_setaffinity failed");
  }
  ~OneCore() { sched_setaffinity(0, sizeof saved_, &saved_); }
  OneCore(const OneCore&) = delete;
  OneCore& operator=(const OneCore&) = delete;

 private:
  cpu_set_t saved_{};
};

struct IngestRun {
  double seconds = 0;
  std::uint64_t measurements = 0, fixes = 0;
};

IngestRun ingest_once(const fs::path& recording, const fs::path& db_path, std::uint64_t expected_measurements) {
  fs::remove(db_path);
  IngestRun out;
  server::store::StoreOptions options;
  options.path = db_path.string();
  server::store::SqliteStore store(options);
  pipeline::LiveConfig config = pipeline::default_live_config();
  pipeline::SourceConfig source;
  source.name = "rec";
  source.parser = "jsonl";
  source.transport = "file:" + recording.string();
  config.sources = {source};
  pipeline::check_live_config(config, "ingest bench");
  pipeline::LiveRun run(config);
  store.put_anchors(config.anchors);
  std::vector<server::store::ReferencePoint> points;
  for (const auto& p : config.reference_points) points.push_back({p.name, p.p});
  const std::vector<std::int64_t> point_ids = store.put_reference_points(points);
  const std::int64_t run_id = store.begin_run("ingest bench", 0, "{}");

  pipeline::FixSinks sinks;
  sinks.store = [&store](server::FixRecord&& r) { store.submit(std::move(r)); };
  sinks.publish = [](const server::FixRecord& r) { bench::keep(static_cast<double>(server::api::fix_message(r).size())); };
  auto record = [&store, run_id](double t, const char* kind, const std::string& tag, std::string line) {
    store.submit_measurement(run_id, t, kind, tag, std::move(line));
  };
  const auto t0 = std::chrono::steady_clock::now();
  const pipeline::CurrentRun current(run_id);
  run.start({&current, point_ids, std::move(sinks), record, nullptr});
  const auto give_up = t0 + std::chrono::seconds(120);
  while (run.sources_health().at(0).at("state") != "finished") {
    if (std::chrono::steady_clock::now() > give_up) throw std::runtime_error("ingest: the file source never finished");
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  run.stop();  // the fusion thread drains the queue and the reorder buffer
  store.flush();
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  const nlohmann::json pipe = run.pipeline_health();
  const auto c = store.counters();
  if (pipe["queue"]["dropped_imu"] != 0 || pipe["queue"]["dropped_other"] != 0)
    throw std::runtime_error("ingest: the pipeline dropped measurements: " + pipe["queue"].dump());
  // The anchors are recorded once more from the configuration (LiveRun announces its geometry).
  out.measurements = c.written_measurements - config.anchors.size();
  out.fixes = c.written_fixes;
  if (out.measurements != expected_measurements || out.fixes != pipe["fusion"]["fixes"].get<std::uint64_t>())
    throw std::runtime_error("ingest: stored " + std::to_string(out.measurements) + " of " +
                             std::to_string(expected_measurements) + " measurements and " + std::to_string(out.fixes) +
                             " fixes of " + pipe["fusion"]["fixes"].dump());
  store.close();
  return out;
}

struct IngestTotals {
  double measurements_per_s = 0, fixes_per_s = 0;
};

const IngestTotals& totals() {
  static const IngestTotals t = [] {
    const fs::path dir = fs::temp_directory_path() / ("uwbfuse-bench-ingest-" + std::to_string(getpid()));
    fs::create_directories(dir);
    IngestTotals out;
    try {
      const OneCore pinned;
      double seconds = 0;
      std::uint64_t measurements = 0, fixes = 0;
      for (std::uint64_t seed = 1; seed <= 3; ++seed) {
        const std::string text = bench::simulate_kit(seed).jsonl;
        const fs::path in = dir / ("seed" + std::to_string(seed) + ".jsonl");
        std::ofstream(in, std::ios::binary) << text;
        drivers::JsonlReader counter;
        counter.feed(reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), [](const drivers::Measurement&) {});
        counter.finish([](const drivers::Measurement&) {});
        const std::uint64_t expected = counter.counters().messages;
        IngestRun best;
        for (int repeat = 0; repeat < 3; ++repeat) {
          const IngestRun r = ingest_once(in, dir / "ingest.db", expected);
          if (repeat == 0 || r.seconds < best.seconds) best = r;
        }
        seconds += best.seconds;
        measurements += best.measurements;
        fixes += best.fixes;
      }
      out.measurements_per_s = static_cast<double>(measurements) / seconds;
      out.fixes_per_s = static_cast<double>(fixes) / seconds;
    } catch (...) {
      fs::remove_all(dir);
      throw;
    }
    fs::remove_all(dir);
    return out;
  }();
  return t;
}

const bool registered =
    bench::add("ingest_measurements_per_s", [] {
      return bench::Result{"ingest_measurements_per_s", totals().measurements_per_s, "measurements/s"};
    }) &&
    bench::add("ingest_fixes_per_s", [] { return bench::Result{"ingest_fixes_per_s", totals().fixes_per_s, "fixes/s"}; });

}  // namespace
