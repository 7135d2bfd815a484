#include "pty_pair.h"

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "test_support.h"

namespace uwbfuse::test {

Pty::Pty() {
  master = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  REQUIRE(master >= 0);
  REQUIRE(::grantpt(master) == 0);
  REQUIRE(::unlockpt(master) == 0);
  slave = ::ptsname(master);
}

Pty::~Pty() { close(); }

void Pty::close() {
  if (master >= 0) ::close(master);
  master = -1;
}

void Pty::write_all(const std::string& bytes) {
  in_odd_chunks(bytes, [&](const char* p, std::size_t n) { REQUIRE(::write(master, p, n) == static_cast<ssize_t>(n)); });
}

std::string Pty::read_n(std::size_t n, std::chrono::milliseconds timeout) {
  std::string out;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (out.size() < n && std::chrono::steady_clock::now() < deadline) {
    pollfd p{master, POLLIN, 0};
    if (::poll(&p, 1, 20) <= 0) continue;
    char buf[256];
    const ssize_t k = ::read(master, buf, sizeof buf);
    if (k > 0) out.append(buf, static_cast<std::size_t>(k));
  }
  return out;
}

void point_link(const std::filesystem::path& link, const std::string& target) {
  const std::filesystem::path tmp = link.string() + ".new";
  std::filesystem::remove(tmp);
  std::filesystem::create_symlink(target, tmp);
  std::filesystem::rename(tmp, link);
}

}  // namespace uwbfuse::test
