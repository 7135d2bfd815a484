#pragma once
// The server's wall clock, Unix epoch milliseconds: the `ts` of fixes, runs, events and tokens.
#include <chrono>
#include <cstdint>

namespace uwbfuse::server::os {

inline std::int64_t wall_clock_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace uwbfuse::server::os
