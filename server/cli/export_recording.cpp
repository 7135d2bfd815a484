// `uwbfuse export-recording`: a stored run's raw measurements as a JSONL recording, so it can be
// re-processed offline (`uwbfuse replay`) with other settings. Replaying the export of a run
// reproduces the fixes the server made live.
#include <cstdio>
#include <fstream>

#include "server/cli/args.h"
#include "server/cli/commands.h"
#include "server/cli/defaults.h"
#include "server/store/store.h"

namespace uwbfuse::cli {

int run_export_recording(std::vector<std::string> argv) {
  Args args(std::move(argv));
  server::store::StoreOptions options;
  options.path = args.take_or("db", "data/uwbfuse.db");
  options.migrations_dir = args.take_or("migrations", default_migrations_dir());
  const auto run_arg = static_cast<std::int64_t>(args.take_uint("run", 0));  // 0: the latest run
  const std::string out_path = args.take_required("out");
  args.finish();

  const auto store_owner = server::store::open_store(options);
  server::store::Store& store = *store_owner;
  std::int64_t run = run_arg;
  if (run > 0) {
    if (!store.run(run))
      throw UsageError("--run: no run " + std::to_string(run) + " in " + store.path() + " (GET /api/v1/runs lists them)");
  } else {
    const auto latest = store.latest_run();
    if (!latest) throw std::runtime_error("no runs in " + store.path() + ": nothing to export");
    run = *latest;
  }

  std::ofstream out(out_path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("cannot write " + out_path + ": check the folder exists and is writable (--out)");
  std::uint64_t bytes = 0;
  const std::uint64_t rows = store.for_each_recording_line(run, [&](std::string_view line) {
    out.write(line.data(), static_cast<std::streamsize>(line.size()));
    if (line.empty() || line.back() != '\n') out.put('\n');
    bytes += line.size();
  });
  out.close();
  if (!out) throw std::runtime_error("writing " + out_path + " failed (disk full?)");
  std::printf("export-recording: run %lld, %llu measurements (%.1f MB) -> %s\n", static_cast<long long>(run),
              static_cast<unsigned long long>(rows), bytes / 1e6, out_path.c_str());
  return 0;
}

}  // namespace uwbfuse::cli
