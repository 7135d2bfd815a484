#include "server/os/thread_role.h"

#include <pthread.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cstdint>

namespace uwbfuse::server::os {
namespace {

constexpr int kBatchNice = 10;
constexpr std::uint64_t kLatencySliceNs = 100'000;  // EEVDF's smallest custom slice

// struct sched_attr of sched_setattr(2): glibc 2.36 has no wrapper and no header for it.
struct SchedAttr {
  std::uint32_t size;
  std::uint32_t sched_policy;  // 0: SCHED_OTHER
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
      SchedAttr a{};
      a.size = sizeof a;
      a.sched_nice = getpriority(PRIO_PROCESS, static_cast<id_t>(tid));
      a.sched_runtime = kLatencySliceNs;
      syscall(SYS_sched_setattr, tid, &a, 0U);
      break;
    }
    case ThreadRole::Normal: break;
    case ThreadRole::Batch:
      // Per thread on Linux: PRIO_PROCESS with a thread id sets that thread's nice only.
      setpriority(PRIO_PROCESS, static_cast<id_t>(tid), getpriority(PRIO_PROCESS, static_cast<id_t>(tid)) + kBatchNice);
      break;
  }
}

}  // namespace uwbfuse::server::os
