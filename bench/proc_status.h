#pragma once
// Resident memory of a process from /proc/PID/status (Linux), for the benchmarks that check that
// memory stays bounded.
#include <fstream>
#include <string>

namespace uwbfuse::bench {

// VmRSS of `pid` in KiB, -1 when unreadable.
inline long rss_kib(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  long value = 0;
  while (in >> key) {
    if (key == "VmRSS:") {
      in >> value;
      return value;
    }
    in.ignore(1 << 10, '\n');
  }
  return -1;
}

}  // namespace uwbfuse::bench
