#pragma once
// A byte stream from a device: a serial port, a TCP connection to a serial-over-IP gateway, an MQTT
// topic a gateway publishes to, a file of recorded device bytes, or stdin. One reader thread owns a transport; nothing here is
// thread-safe. Errors meant for the user (open failures) are TransportError with a message that
// says what to do.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace uwbfuse::drivers::transport {

struct TransportError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class ReadStatus {
  Data,     // n > 0 bytes were read
  Timeout,  // nothing arrived within the timeout
  Closed,   // end of stream: the peer closed, the device went away, or a file/stdin ran out
  Failed,   // an I/O error (error says which); the transport must be closed and reopened
};

struct ReadResult {
  ReadStatus status = ReadStatus::Timeout;
  std::size_t n = 0;
  std::string error;  // Closed / Failed: what happened, for the health page
};

class Transport {
 public:
  virtual ~Transport() = default;
  // Throws TransportError. May block for a bounded time (TCP: the connect timeout).
  virtual void open() = 0;
  // Waits at most `timeout` for bytes; returns as soon as any are available.
  virtual ReadResult read_some(std::uint8_t* buf, std::size_t cap, std::chrono::milliseconds timeout) = 0;
  // Sends bytes to the device (commands). Throws TransportError. Files and stdin discard them.
  virtual void write(const std::uint8_t* data, std::size_t size) = 0;
  virtual void close() = 0;
  // The transport as the user wrote it, e.g. "serial:/dev/ttyACM0?baud=115200".
  virtual std::string describe() const = 0;
  // True when Closed means "there is no more" (file, stdin) rather than "connection lost, retry".
  virtual bool end_is_final() const { return false; }
  // True when the reader may pause without losing bytes (a file: they wait on disk). Its messages
  // then wait for room in the pipeline instead of displacing older ones.
  virtual bool pausing_is_lossless() const { return false; }
  // True when a connection with nothing to say is healthy (a quiet MQTT topic: the protocol's
  // keepalive finds a dead broker), so silence is no reason to reconnect.
  virtual bool silence_is_idle() const { return false; }
  // Messages the transport itself had to drop (too large, or over its bound), since it was made.
  virtual std::uint64_t dropped_messages() const { return 0; }
};

}  // namespace uwbfuse::drivers::transport
