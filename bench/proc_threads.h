#pragma once
// CPU time and context switches of a process's threads, grouped by thread name (Linux /proc), for
// uwbfuse-load: unlike latency these do not depend much on what else the shared machine runs, so
// they show what a change costs (a voluntary switch is a thread going to sleep, i.e. one wakeup
// later; an involuntary one is a preemption).
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>

namespace uwbfuse::bench {

struct ThreadGroupStats {
  int threads = 0;
  double cpu_s = 0;           // user + system
  long long voluntary = 0;    // context switches: went to sleep
  long long involuntary = 0;  // context switches: preempted
};

// CPU seconds (user + system) from a /proc/<pid>/stat or /proc/<pid>/task/<tid>/stat file; a
// negative value when it cannot be read (the thread ended meanwhile).
inline double proc_cpu_s(const std::filesystem::path& stat_file) {
  std::ifstream in(stat_file);
  const std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = stat.rfind(')');  // the name may contain spaces
  if (close == std::string::npos) return -1;
  std::istringstream fields(stat.substr(close + 2));
  std::string skip;
  for (int i = 3; i < 14; ++i) fields >> skip;  // state .. cmajflt
  double utime = 0, stime = 0;
  fields >> utime >> stime;
  return (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

// Thread name -> totals over the threads of that name.
inline std::map<std::string, ThreadGroupStats> thread_stats(int pid) {
  namespace fs = std::filesystem;
  std::map<std::string, ThreadGroupStats> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/proc/" + std::to_string(pid) + "/task", ec)) {
    std::string comm;
    std::getline(std::ifstream(entry.path() / "comm"), comm);
    const double cpu = proc_cpu_s(entry.path() / "stat");
    if (comm.empty() || cpu < 0) continue;
    ThreadGroupStats& g = out[comm];
    ++g.threads;
    g.cpu_s += cpu;
    std::ifstream status(entry.path() / "status");
    long long n = 0;
    for (std::string key; status >> key;) {
      if (key == "voluntary_ctxt_switches:" && status >> n) g.voluntary += n;
      else if (key == "nonvoluntary_ctxt_switches:" && status >> n) g.involuntary += n;
      else status.ignore(1 << 10, '\n');
    }
  }
  return out;
}

}  // namespace uwbfuse::bench
