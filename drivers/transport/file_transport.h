#pragma once
// Raw device bytes from a file (a capture of a serial line), optionally paced at a byte rate so
// a live run sees them arrive as the device would have sent them. End of file is the end of the
// source (Closed, final). Commands written to a file source are discarded.
#include <chrono>
#include <string>

#include "drivers/transport/transport.h"
#include "drivers/transport/transport_spec.h"

namespace uwbfuse::drivers::transport {

class FileTransport final : public Transport {
 public:
  FileTransport(FileSettings settings, std::string text);
  ~FileTransport() override;

  void open() override;
  ReadResult read_some(std::uint8_t* buf, std::size_t cap, std::chrono::milliseconds timeout) override;
  void write(const std::uint8_t*, std::size_t) override {}
  void close() override;
  std::string describe() const override { return text_; }
  bool end_is_final() const override { return true; }
  bool pausing_is_lossless() const override { return true; }

 private:
  FileSettings settings_;
  std::string text_;
  int fd_ = -1;
  std::chrono::steady_clock::time_point opened_;
  std::uint64_t delivered_ = 0;
};

}  // namespace uwbfuse::drivers::transport
