// Thread roles as the OS sees them: read back through /proc and sched_getattr(2), not through the
// code that set them.
#include <sys/syscall.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "server/http/http_server.h"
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

TEST_CASE("a latency thread asks for a 100 us slice and keeps its nice; a normal thread is only named",
          "[os.thread_role]") {
  const int base = nice_of(std::filesystem::path("/proc/self/task") / std::to_string(syscall(SYS_gettid)));
  int latency_nice = 99;
  std::uint64_t latency_slice = 1, normal_slice = 1;
  std::string latency_name, normal_name;
  std::thread([&] {
    set_thread_role("test-latency", ThreadRole::Latency);
    latency_name = read_line("/proc/thread-self/comm");
    latency_slice = slice_ns(static_cast<pid_t>(syscall(SYS_gettid)));
    latency_nice = nice_of("/proc/thread-self");
  }).join();
  std::thread([&] {
    set_thread_role("test-normal", ThreadRole::Normal);
    normal_name = read_line("/proc/thread-self/comm");
    normal_slice = slice_ns(static_cast<pid_t>(syscall(SYS_gettid)));
  }).join();
  CHECK(latency_name == "test-latency");
  CHECK(normal_name == "test-normal");
  CHECK(latency_nice == base);
  if (kernel_has_custom_slices()) {
    CHECK(latency_slice == 100'000);
    CHECK(normal_slice != 100'000);  // the kernel's default (about 3 ms)
  } else {
    WARN("kernel before 6.12: no custom slices, the latency hint is ignored");
  }
}

TEST_CASE("a running server's io thread is a latency thread; the SQLite writer is named", "[os.thread_role]") {
  uwbfuse::server::http::HttpServerOptions o;
  o.port = 0;
  uwbfuse::server::http::HttpServer server(o, nullptr);
  server.start();
  uwbfuse::test::TempDir dir;
  uwbfuse::server::store::SqliteStore store(uwbfuse::test::options_for(dir));
  std::filesystem::path io, writer;
  for (int i = 0; i < 200 && (io.empty() || writer.empty()); ++i) {  // named once each thread runs
    io = task_named("uwbfuse-io");
    writer = task_named("uwbfuse-store");
    if (io.empty() || writer.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  REQUIRE_FALSE(io.empty());
  REQUIRE_FALSE(writer.empty());
  if (kernel_has_custom_slices()) {
    CHECK(slice_ns(static_cast<pid_t>(std::stoi(io.filename().string()))) == 100'000);
    CHECK(slice_ns(static_cast<pid_t>(std::stoi(writer.filename().string()))) != 100'000);
  }
  server.stop();
}
