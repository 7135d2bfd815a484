#include "server_process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace uwbfuse::test {

namespace {

// The inherited environment with `extra` ("NAME=value") added or replacing same-named entries.
// Built before fork(): the child may only call async-signal-safe functions.
std::vector<std::string> child_environment(const std::vector<std::string>& extra) {
  std::vector<std::string> out;
  auto name_of = [](const std::string& e) { return e.substr(0, e.find('=') + 1); };
  for (char** e = environ; *e; ++e) {
    const std::string entry = *e;
    bool replaced = false;
    for (const auto& x : extra) replaced = replaced || name_of(x) == name_of(entry);
    if (!replaced) out.push_back(entry);
  }
  out.insert(out.end(), extra.begin(), extra.end());
  return out;
}

}  // namespace

ServerProcess::ServerProcess(const std::string& binary, const std::vector<std::string>& args, const ChildOptions& options) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  int in[2] = {-1, -1};
  // CLOEXEC on the test's ends: a later child must not hold this one's stdin open.
  if (options.stdin_pipe && pipe2(in, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  std::vector<std::string> env = child_environment(options.env);
  std::vector<char*> envp;
  for (auto& e : env) envp.push_back(e.data());
  envp.push_back(nullptr);
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(binary.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_ = fork();
  if (pid_ < 0) throw std::runtime_error("fork failed");
  if (pid_ == 0) {
    dup2(fds[1], STDOUT_FILENO);  // dup2 clears CLOEXEC on the copy
    if (in[0] >= 0) dup2(in[0], STDIN_FILENO);
    ::signal(SIGPIPE, SIG_DFL);  // an ignored signal stays ignored across exec
    execve(binary.c_str(), argv.data(), envp.data());
    _exit(127);
  }
  close(fds[1]);
  out_fd_ = fds[0];
  if (in[0] >= 0) {
    close(in[0]);
    in_fd_ = in[1];
  }
}

bool ServerProcess::write_stdin(const std::string& bytes) {
  // A child that is gone must fail the write, not kill the test with SIGPIPE.
  ::signal(SIGPIPE, SIG_IGN);
  std::size_t at = 0;
  while (at < bytes.size() && in_fd_ >= 0) {
    const ssize_t n = ::write(in_fd_, bytes.data() + at, bytes.size() - at);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;  // EPIPE: the child closed its stdin or exited
    at += static_cast<std::size_t>(n);
  }
  return at == bytes.size();
}

void ServerProcess::close_stdin() {
  if (in_fd_ >= 0) ::close(in_fd_);
  in_fd_ = -1;
}

ServerProcess::~ServerProcess() {
  if (!exited_ && pid_ > 0) {
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
  if (out_fd_ >= 0) close(out_fd_);
  close_stdin();
}

std::optional<std::string> ServerProcess::read_line(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (auto nl = buffer_.find('\n'); nl != std::string::npos) {
      std::string line = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      seen_ += line + "\n";
      return line;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return std::nullopt;
    pollfd p{out_fd_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(left.count())) <= 0) return std::nullopt;
    char buf[4096];
    const ssize_t n = ::read(out_fd_, buf, sizeof buf);
    if (n <= 0) return std::nullopt;
    buffer_.append(buf, static_cast<std::size_t>(n));
  }
}

std::optional<std::string> ServerProcess::wait_for(const std::string& needle, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    auto line = read_line(left);
    if (!line) return std::nullopt;
    if (line->find(needle) != std::string::npos) return line;
  }
  return std::nullopt;
}

void ServerProcess::signal(int sig) {
  if (!exited_) kill(pid_, sig);
}

std::optional<int> ServerProcess::wait(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      exited_ = true;
      while (read_line(std::chrono::milliseconds(50))) {
      }
      if (WIFEXITED(status)) return WEXITSTATUS(status);
      if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
      return -1;
    }
    // Keep draining stdout so the child never blocks on a full pipe.
    read_line(std::chrono::milliseconds(20));
  }
  return std::nullopt;
}

std::vector<std::string> with_stderr(const std::string& binary, const std::vector<std::string>& args) {
  std::vector<std::string> v{"-c", "exec \"$0\" \"$@\" 2>&1", binary};
  v.insert(v.end(), args.begin(), args.end());
  return v;
}

TempDir::TempDir(const std::string& prefix) {
  std::string tmpl = "/tmp/" + prefix + "-XXXXXX";
  if (!mkdtemp(tmpl.data())) throw std::runtime_error("cannot create a temporary directory " + tmpl);
  path = tmpl;
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path, ec);
}

int port_from_listening_line(const std::string& line) {
  const auto colon = line.rfind(':');
  if (colon == std::string::npos) return -1;
  return std::stoi(line.substr(colon + 1));
}

std::pair<int, std::string> run_to_end(const std::string& binary, const std::string& args) {
  ServerProcess p("/bin/sh", {"-c", binary + " " + args + " 2>&1"});
  std::string out;
  while (auto line = p.read_line(std::chrono::seconds(30))) out += *line + "\n";
  const auto code = p.wait(std::chrono::seconds(30));
  if (!code) throw std::runtime_error(binary + " " + args + " did not end");
  return {*code, out};
}

std::string create_token(const std::string& binary, const std::string& db, const std::string& role) {
  ServerProcess p(binary, {"token", "create", "--role", role, "--name", "test-" + role, "--db", db});
  std::string token;
  // The token is the one line without a space (the others are sentences).
  while (auto line = p.read_line(std::chrono::seconds(30)))
    if (!line->empty() && line->find(' ') == std::string::npos) token = *line;
  const auto code = p.wait(std::chrono::seconds(30));
  if (!code || *code != 0 || token.size() < 16) throw std::runtime_error("token create failed for " + db);
  return token;
}

}  // namespace uwbfuse::test
