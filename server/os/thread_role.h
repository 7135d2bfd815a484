// What each of the server's threads is, told to the OS: a name (per-thread CPU in uwbfuse-load,
// `top -H`, `perf`) and, for the two ends of the latency/throughput trade, a scheduling hint.
//
// With 2 cores shared by fusion, the SQLite writer, the network thread and whatever else the
// machine runs, a fix's WebSocket latency is mostly time spent waiting for a core. So:
//  - Latency threads (the network io threads) ask for a short scheduler slice (100 us). On Linux
//    6.12 and later (EEVDF with custom slices) a waking task with a shorter slice preempts the
//    running one instead of waiting for its slice to end; older kernels ignore the request.
//  - Batch threads (the SQLite writer, which commits every 100 ms) run at nice +10: a woken
//    latency thread then gets a core at once, and the writer still has the whole core whenever
//    nothing else wants it. Its queue's backpressure (Store::submit blocks) keeps it from
//    falling behind for long, so nothing is lost.
// Measured with uwbfuse-load: docs/benchmarks.md ("end of session 7").
#pragma once

namespace uwbfuse::server::os {

enum class ThreadRole {
  Latency,  // wakes per event and must answer within a millisecond
  Normal,   // default scheduling
  Batch,    // throughput only: may wait while latency threads run
};

// Names the calling thread (at most 15 characters are kept) and applies the role's scheduling.
// Best effort: a hint the OS refuses changes nothing else, so failures are ignored.
void set_thread_role(const char* name, ThreadRole role);

}  // namespace uwbfuse::server::os
