// What each of the server's threads is, told to the OS: a name (per-thread CPU in uwbfuse-load,
// `top -H`, `perf`) and, for the threads a fix's WebSocket latency waits on, a scheduling hint.
//
// With 2 cores shared by fusion, the SQLite writer, the network thread and whatever else the
// machine runs, a fix's WebSocket latency is mostly time spent waiting for a core. Latency
// threads (the network io threads) ask for a short scheduler slice (100 us): on Linux 6.12 and
// later (EEVDF with custom slices) a waking task with a shorter slice preempts the running one
// instead of waiting for its slice to end; older kernels ignore the request. With a CPU-bound
// process beside the server, this took the stream's p99 at 100 tags and 50 clients from 5.96 to
// 4.59 ms (medians of 6 interleaved runs); on an otherwise idle machine it made no difference.
//
// Not done, measured: running the SQLite writer at nice +10 as well gave no further latency gain
// and cost 5-10 % of the one-core ingest rate. docs/benchmarks.md ("session 7").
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
