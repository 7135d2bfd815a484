#pragma once
// Runs the real `uwbfuse` binary as a child process for integration tests: reads its stdout line
// by line with a deadline, signals it, and waits for its exit status.
#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace uwbfuse::test {

class ServerProcess {
 public:
  ServerProcess(const std::string& binary, const std::vector<std::string>& args);
  ~ServerProcess();  // kills the child if it is still running
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  // The next stdout line, or nullopt at end of output or when the deadline passes.
  std::optional<std::string> read_line(std::chrono::milliseconds timeout);
  // Reads lines until one contains `needle`; returns it (nullopt on timeout / EOF).
  std::optional<std::string> wait_for(const std::string& needle, std::chrono::milliseconds timeout);
  // Every line read so far, for failure messages.
  const std::string& output() const { return seen_; }
  pid_t pid() const { return pid_; }

  void signal(int sig);
  // Exit code (or 128 + signal); nullopt if it did not exit in time.
  std::optional<int> wait(std::chrono::milliseconds timeout);

 private:
  pid_t pid_ = -1;
  int out_fd_ = -1;
  std::string buffer_;
  std::string seen_;
  bool exited_ = false;
};

// Arguments for ServerProcess("/bin/sh", ...) that run `binary args...` with its stderr (the
// structured log, the error messages) merged into the stdout the test reads.
std::vector<std::string> with_stderr(const std::string& binary, const std::vector<std::string>& args);

// A fresh directory under /tmp named after `prefix`, removed with everything in it.
struct TempDir {
  explicit TempDir(const std::string& prefix);
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::filesystem::path path;
};

// The port in "listening on http://127.0.0.1:PORT" (or https://).
int port_from_listening_line(const std::string& line);

}  // namespace uwbfuse::test
