// Thread roles as the OS sees them: read back through /proc and sched_getattr(2), not through the
// code that set them.
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "server/os/thread_role.h"
#include "store_test_util.h"

using uwbfuse::server::os::set_thread_role;
using uwbfuse::server::os::ThreadRole;

namespace {

std::string read_line(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::string s;
  std::getline(in, s);
  return s;
}

// Field 19 of /proc/self/task/<tid>/stat: the thread's nice.
int nice_of(const std::filesystem::path& task) {
  const std::string stat = read_line(task / "stat");
  std::istringstream rest(stat.substr(stat.rfind(')') + 2));  // the name may contain spaces
  std::string field;
  for (int i = 3; i <= 19; ++i) rest >> field;
  return std::stoi(field);
}

std::filesystem::path task_named(const std::string& name) {
  for (const auto& t : std::filesystem::directory_iterator("/proc/self/task"))
    if (read_line(t.path() / "comm") == name) return t.path();
  return {};
}

// sched_getattr(2)'s sched_runtime: the custom slice of a SCHED_OTHER thread on Linux >= 6.12.
std::uint64_t slice_ns(pid_t tid) {
  struct {
    std::uint32_t size, policy;
    std::uint64_t flags;
    std::int32_t nice;
    std::uint32_t prio;
    std::uint64_t runtime, deadline, period, util_min_max;
  } a{};
  if (syscall(SYS_sched_getattr, tid, &a, static_cast<unsigned>(sizeof a), 0U) != 0) return 0;
  return a.runtime;
}

bool kernel_has_custom_slices() {  // EEVDF custom slices arrived in Linux 6.12
  utsname u{};
  uname(&u);
  int major = 0, minor = 0;
  std::sscanf(u.release, "%d.%d", &major, &minor);
  return major > 6 || (major == 6 && minor >= 12);
}

}  // namespace

TEST_CASE("a batch thread runs 10 nice levels below its creator, a latency thread asks for a 100 us slice",
          "[os.thread_role]") {
  const int base = nice_of(std::filesystem::path("/proc/self/task") / std::to_string(syscall(SYS_gettid)));
  int batch_nice = 99, normal_nice = 99;
  std::uint64_t latency_slice = 1, normal_slice = 1;
  std::string batch_name;
  std::thread([&] {
    set_thread_role("test-batch", ThreadRole::Batch);
    batch_name = read_line("/proc/thread-self/comm");
    batch_nice = nice_of("/proc/thread-self");
  }).join();
  std::thread([&] {
    set_thread_role("test-latency", ThreadRole::Latency);
    latency_slice = slice_ns(static_cast<pid_t>(syscall(SYS_gettid)));
    normal_nice = nice_of("/proc/thread-self");  // a latency thread keeps its nice
  }).join();
  std::thread([&] {
    set_thread_role("test-normal", ThreadRole::Normal);
    normal_slice = slice_ns(static_cast<pid_t>(syscall(SYS_gettid)));
  }).join();
  CHECK(batch_name == "test-batch");
  CHECK(batch_nice == std::min(base + 10, 19));
  CHECK(normal_nice == base);
  if (kernel_has_custom_slices()) {
    CHECK(latency_slice == 100'000);
    CHECK(normal_slice != 100'000);  // the kernel's default (3 ms on 6.12)
  } else {
    WARN("kernel before 6.12: no custom slices, the latency hint is ignored");
  }
}

TEST_CASE("the store's SQLite writer runs as a batch thread", "[os.thread_role]") {
  uwbfuse::test::TempDir dir;
  uwbfuse::server::store::Store store(uwbfuse::test::options_for(dir));
  std::filesystem::path writer;
  for (int i = 0; i < 200 && writer.empty(); ++i) {  // named as soon as the thread runs
    writer = task_named("uwbfuse-store");
    if (writer.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  REQUIRE_FALSE(writer.empty());
  const int base = nice_of(std::filesystem::path("/proc/self/task") / std::to_string(syscall(SYS_gettid)));
  CHECK(nice_of(writer) == std::min(base + 10, 19));
}
