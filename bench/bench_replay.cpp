// `uwbfuse replay` end to end: JSONL file in, CSV file out, through the very function the binary
// runs (cli::run_replay: JsonlReader -> FusionStage -> TagEngine -> fixes CSV). The recordings
// are the simulated paper run for seeds 1..3 (what `uwbfuse simulate --seed N` writes), made in
// a temporary folder and removed afterwards. Measurements per second = measurements read / time.
#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "bench/bench_recording.h"
#include "bench/bench_registry.h"
#include "drivers/recording/jsonl_reader.h"
#include "server/cli/commands.h"

namespace {

using namespace uwbfuse;
namespace fs = std::filesystem;

// run_replay prints its summary on stdout, which carries the benchmark's JSON, and the effective
// estimator settings on stderr once per run: silence both (its exit code says whether it worked).
int replay_quietly(const std::string& in, const std::string& out) {
  std::fflush(stdout);
  std::fflush(stderr);
  const int saved_out = dup(1), saved_err = dup(2);
  const int null_fd = open("/dev/null", O_WRONLY);
  if (saved_out < 0 || saved_err < 0 || null_fd < 0) throw std::runtime_error("cannot redirect stdout and stderr");
  dup2(null_fd, 1);
  dup2(null_fd, 2);
  close(null_fd);
  auto restore = [&] {
    std::fflush(stdout);
    std::fflush(stderr);
    dup2(saved_out, 1);
    dup2(saved_err, 2);
    close(saved_out);
    close(saved_err);
  };
  int rc = -1;
  try {
    rc = cli::run_replay({"--in", in, "--out", out});
  } catch (...) {
    restore();
    throw;
  }
  restore();
  return rc;
}

bench::Result replay() {
  const fs::path dir = fs::temp_directory_path() / ("uwbfuse-bench-replay-" + std::to_string(getpid()));
  fs::create_directories(dir);
  double seconds = 0;
  std::uint64_t measurements = 0;
  try {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      const std::string text = bench::simulate_kit(seed).jsonl;
      const std::string in = (dir / ("seed" + std::to_string(seed) + ".jsonl")).string();
      const std::string out = (dir / ("seed" + std::to_string(seed) + ".csv")).string();
      std::ofstream(in, std::ios::binary) << text;
      drivers::JsonlReader counter;
      counter.feed(reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), [](const drivers::Measurement&) {});
      counter.finish([](const drivers::Measurement&) {});
      measurements += counter.counters().messages;
      seconds += bench::best_of(5, [&] {
        if (replay_quietly(in, out) != 0) throw std::runtime_error("replay failed");
      });
      if (fs::file_size(out) < 1000) throw std::runtime_error("replay wrote no fixes");
    }
  } catch (...) {
    fs::remove_all(dir);
    throw;
  }
  fs::remove_all(dir);
  return {"replay_measurements_per_s", static_cast<double>(measurements) / seconds, "measurements/s"};
}

const bool registered = bench::add("replay_measurements_per_s", replay);

}  // namespace
