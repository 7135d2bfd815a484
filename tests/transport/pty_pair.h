#pragma once
// A pseudo-terminal standing in for a USB-serial device: the master side is the device's end,
// the slave (/dev/pts/N) is what the host opens. Unplug = close the master; replug = a new pair
// behind the same symlink (point_link), as udev does with /dev/serial/by-id names.
#include <chrono>
#include <filesystem>
#include <string>

namespace uwbfuse::test {

struct Pty {
  int master = -1;
  std::string slave;
  Pty();  // CLOEXEC: a forked server must not hold the device's end open
  ~Pty();
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;
  void close();
  // Writes `bytes` in odd-sized pieces (fails the test on a short write).
  void write_all(const std::string& bytes);
  // What the host sent to the device, waiting up to `timeout` for `n` bytes.
  std::string read_n(std::size_t n, std::chrono::milliseconds timeout);
};

// Points `link` at `target` atomically.
void point_link(const std::filesystem::path& link, const std::string& target);

}  // namespace uwbfuse::test
