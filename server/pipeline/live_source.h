#pragma once
// One live source: a reader thread that owns a transport and a parser, puts every measurement's
// time on the run clock (ClockAligner from the arrival times, or the arrival time itself for
// devices that send none) and pushes it into the shared MeasurementQueue. A `jsonl` source on a
// live transport (not a file or stdin) keeps the sender's stamps, as a replay keeps a
// recording's, and aligns that clock the same way only to say when each line happened
// (QueuedMeasurement::happened_s), which the reorder stage releases by.
//
// States: connecting -> running; a lost connection -> disconnected (waits reconnect.initial_s)
// -> connecting; a failed attempt -> backing-off (exponential delay, capped) -> connecting.
// A file or stdin that ends -> finished. stop() -> stopped. The server never restarts for it.
// Connected but no byte for config.silent_after_s -> silent (back to running with the next byte);
// a TCP or serial source silent for as long again is dropped and reconnected (a half-open TCP
// connection or a wedged USB adapter otherwise never recovers). Files, stdin and MQTT (whose
// keepalive finds a dead broker; a quiet topic is healthy) just wait.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "drivers/measurement.h"
#include "drivers/time/clock_aligner.h"
#include "drivers/transport/backoff.h"
#include "drivers/transport/transport.h"
#include "server/pipeline/device_pacer.h"
#include "server/pipeline/live_config.h"
#include "server/pipeline/measurement_queue.h"
#include "server/pipeline/rate_meter.h"
#include "server/pipeline/source_device.h"

namespace uwbfuse::pipeline {

enum class SourceState { Connecting, Running, Silent, Disconnected, BackingOff, Finished, Stopped };
const char* to_string(SourceState s);

// Seconds since the run started, on the monotonic clock: the run clock of live fixes.
struct RunClock {
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  double now_s() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); }
};

struct SourceStatus {
  std::string name, parser, transport;
  SourceState state = SourceState::Connecting;
  double retry_in_s = std::numeric_limits<double>::quiet_NaN();  // disconnected / backing-off
  std::uint64_t bytes = 0, messages = 0;
  double bytes_per_s = 0, messages_per_s = 0;
  drivers::ParserCounters parser_counters;  // over the source's whole life
  std::uint64_t connects = 0;         // successful opens
  std::uint64_t disconnects = 0;      // lost connections (peer closed, unplugged, I/O error)
  std::uint64_t failed_attempts = 0;  // opens that failed
  std::uint64_t write_errors = 0;     // connect commands that could not be sent
  std::uint64_t clock_resets = 0;     // clock alignment restarted (reconnect or device clock jump)
  std::uint64_t clock_relearns = 0;   // clock offset re-anchored (a lasting step under the jump threshold)
  std::uint64_t silences = 0;         // times the connection went silent (see silent_after_s)
  std::uint64_t silent_reconnects = 0;  // silent TCP / serial connections dropped and reopened
  std::uint64_t transport_dropped = 0;  // messages the transport dropped (MQTT payloads over its limit)
  std::uint64_t other_shard = 0;      // measurements of tags another shard fuses: not queued
  std::string last_error;             // the latest failure, for the user
  double last_byte_age_s = std::numeric_limits<double>::quiet_NaN();  // s since the last byte
};

class LiveSource {
 public:
  // `transport` may be null: it is then made from config.transport (tests pass their own).
  LiveSource(SourceConfig config, int index, MeasurementQueue& queue, const RunClock& clock,
             drivers::transport::BackoffPolicy reconnect, std::unique_ptr<drivers::transport::Transport> transport = {});
  ~LiveSource();
  LiveSource(const LiveSource&) = delete;
  LiveSource& operator=(const LiveSource&) = delete;

  // The tags this instance fuses (`serve --shard`): the others' measurements are counted and
  // never queued, so neither the queue nor the reorder buffer carries them. Before start().
  void set_shard(Shard shard) { shard_ = shard; }
  void start();
  // Ends the thread within about one read timeout (plus a TCP connect timeout at worst).
  void stop();

  SourceStatus status() const;  // thread-safe snapshot
  // Its transport waits for the pipeline instead of losing bytes (a file read as fast as it is taken).
  bool lossless() const { return transport_->pausing_is_lossless(); }
  const SourceConfig& config() const { return config_; }

  static constexpr std::chrono::milliseconds kReadTimeout{200};
  static constexpr std::size_t kReadChunk = 4096;  // bytes per read
  // Quiet this long after bytes, the input has paused (Parser::input_paused): longer than the
  // gaps inside one burst of a gateway's lines, far shorter than its batch period.
  static constexpr std::chrono::milliseconds kPauseGap{5};

 private:
  void run();
  bool connect_once();  // false when stopped meanwhile
  // Reads until the connection ends; returns its ReadResult (Closed/Failed) or Timeout if stopped.
  drivers::transport::ReadResult pump();
  void feed(const std::uint8_t* data, std::size_t n, double arrival_s);
  // The input paused after bytes that arrived at arrival_s.
  void paused(double arrival_s);
  // The status after the parser ran on n bytes (0 for a pause).
  void account(std::size_t n, double arrival_s, std::uint64_t jumps_before, std::uint64_t relearns_before);
  // Aligns each measurement's time and queues it.
  drivers::MeasurementSink sink_for(double arrival_s);
  bool wait_s(double seconds);  // false when stop() was called
  void set_state(SourceState s, double retry_in_s = std::numeric_limits<double>::quiet_NaN());
  void note_error(const std::string& e);

  SourceState announced_ = SourceState::Stopped;
  std::string announced_error_;
  const SourceConfig config_;
  const int index_;
  MeasurementQueue& queue_;
  const RunClock& clock_;
  drivers::transport::Backoff backoff_;
  std::unique_ptr<drivers::transport::Transport> transport_;
  std::unique_ptr<drivers::Parser> parser_;
  const drivers::ParserInfo& info_;
  drivers::ClockAligner aligner_;
  // The parser's t is on the sender's own clock (jsonl on a live transport), not the run clock.
  bool sender_clock_ = false;
  ConnectPlan plan_;
  std::optional<DevicePacer> pacer_;  // file:...?pace=device
  Shard shard_;
  std::uint64_t other_shard_ = 0;  // reader thread's count, copied into status_ by account()

  std::thread thread_;
  std::mutex wake_mu_;
  std::condition_variable wake_;
  bool stop_ = false;

  mutable std::mutex status_mu_;
  SourceStatus status_;
  double retry_at_s_ = std::numeric_limits<double>::quiet_NaN();
  double last_byte_s_ = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t transport_dropped_ = 0;  // reader thread's copy
  RateMeter meter_;
};

}  // namespace uwbfuse::pipeline
