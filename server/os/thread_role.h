// What each of the server's threads is, told to the OS: a name (per-thread CPU in uwbfuse-load,
// `top -H`, `perf`) and, for the threads a fix's WebSocket latency waits on, a scheduling hint.
//
// When fusion, the SQLite writer, the network thread and whatever else the machine runs share a
// few cores, a fix's WebSocket latency is mostly time spent waiting for a core. Latency
// threads (the network io threads) ask for a short scheduler slice (100 us): on Linux 6.12 and
// later (EEVDF with custom slices) a waking task with a shorter slice preempts the running one
// instead of waiting for its slice to end; older kernels ignore the request. It matters only when
// something CPU-bound shares the io thread's core (docs/benchmarks.md, "Load test").
//
// The SQLite writer keeps the default priority: lowering it bought no latency and slowed ingest.
#pragma once

namespace uwbfuse::server::os {

enum class ThreadRole {
  Latency,  // wakes per event and must answer within a millisecond
  Normal,   // default scheduling
};

// Names the calling thread (at most 15 characters are kept) and applies the role's scheduling.
// Best effort: a hint the OS refuses changes nothing else, so failures are ignored.
void set_thread_role(const char* name, ThreadRole role);

}  // namespace uwbfuse::server::os
