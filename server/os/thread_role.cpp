#include "server/os/thread_role.h"

#include <pthread.h>
#include <sched.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cstdint>

namespace uwbfuse::server::os {
namespace {

constexpr std::uint64_t kLatencySliceNs = 100'000;  // EEVDF's smallest custom slice

// struct sched_attr of sched_setattr(2): glibc 2.36 has no wrapper and no header for it.
struct SchedAttr {
  std::uint32_t size;
  std::uint32_t sched_policy;
  std::uint64_t sched_flags;
  std::int32_t sched_nice;
  std::uint32_t sched_priority;
  std::uint64_t sched_runtime;  // for SCHED_OTHER on Linux >= 6.12: the requested slice, ns
  std::uint64_t sched_deadline;
  std::uint64_t sched_period;
};

}  // namespace

void set_thread_role(const char* name, ThreadRole role) {
  pthread_setname_np(pthread_self(), name);
  const auto tid = static_cast<pid_t>(syscall(SYS_gettid));
  switch (role) {
    case ThreadRole::Latency: {
      // Read, change the slice, write back: a policy and nice the operator chose (chrt, systemd's
      // CPUSchedulingPolicy=, nice) stay as they are. Real-time policies have no slice to set.
      SchedAttr a{};
      if (syscall(SYS_sched_getattr, tid, &a, static_cast<unsigned>(sizeof a), 0U) != 0) break;
      if (a.sched_policy != SCHED_OTHER && a.sched_policy != SCHED_BATCH) break;
      a.size = sizeof a;
      a.sched_runtime = kLatencySliceNs;
      syscall(SYS_sched_setattr, tid, &a, 0U);
      break;
    }
    case ThreadRole::Normal: break;
  }
}

}  // namespace uwbfuse::server::os
