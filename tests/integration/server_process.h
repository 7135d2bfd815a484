#pragma once
// Runs the real `uwbfuse` binary as a child process for integration tests: reads its stdout line
// by line with a deadline, optionally writes its stdin, signals it, and waits for its exit status.
#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace uwbfuse::test {

struct ChildOptions {
  // "NAME=value" entries added to (or replacing) the inherited environment, e.g. LD_PRELOAD.
  std::vector<std::string> env;
  // Give the child a pipe as its standard input (write_stdin / close_stdin); otherwise it
  // inherits the test's.
  bool stdin_pipe = false;
};

class ServerProcess {
 public:
  ServerProcess(const std::string& binary, const std::vector<std::string>& args, const ChildOptions& options = {});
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

  // Writes all of `bytes` to the child's stdin pipe; false if the child closed its end.
  bool write_stdin(const std::string& bytes);
  // End of input for the child.
  void close_stdin();

  void signal(int sig);
  // Exit code (or 128 + signal); nullopt if it did not exit in time.
  std::optional<int> wait(std::chrono::milliseconds timeout);

 private:
  pid_t pid_ = -1;
  int out_fd_ = -1;
  int in_fd_ = -1;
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

// Runs `binary args` (`args`: one shell command line) to its end, stderr merged into stdout: its
// exit code and everything it printed. Throws if it has not ended 30 s after its output closed.
std::pair<int, std::string> run_to_end(const std::string& binary, const std::string& args);

// `binary token create --role ROLE` on the database `db`: the token it prints (throws if none).
std::string create_token(const std::string& binary, const std::string& db, const std::string& role);

}  // namespace uwbfuse::test
