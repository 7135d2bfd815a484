#pragma once
// Device bytes from an MQTT broker (a serial-to-MQTT gateway, or recording lines published by
// another program): each message's payload is what the parser would have read from the line, in
// arrival order. libmosquitto is the client; this reader thread runs its network loop itself
// (mosquitto_loop inside read_some), so nothing else touches the connection.
//
// A lost broker is a lost connection (Failed): LiveSource reopens it with its back-off, as for
// TCP. A quiet topic is not a dead connection (MQTT keepalive finds those), so silence is never a
// reason to reconnect. With qos=1 and a client_id the broker keeps the subscription and queues
// what arrives while this client is away (a persistent session); otherwise the session is clean.
#include <cstdint>
#include <string>

#include "drivers/transport/transport.h"
#include "drivers/transport/transport_spec.h"

struct mosquitto;
struct mosquitto_message;

namespace uwbfuse::drivers::transport {

class MqttTransport final : public Transport {
 public:
  // The largest payload taken (bigger ones are dropped and counted: no device line is that long),
  // and what a read may still hold from one network-loop pass.
  static constexpr std::size_t kMaxPayload = 1 << 20;
  static constexpr std::size_t kMaxPending = 4 << 20;

  MqttTransport(MqttSettings settings, std::string text);
  ~MqttTransport() override;
  MqttTransport(const MqttTransport&) = delete;
  MqttTransport& operator=(const MqttTransport&) = delete;

  void open() override;
  ReadResult read_some(std::uint8_t* buf, std::size_t cap, std::chrono::milliseconds timeout) override;
  // A gateway configures its device itself: commands are discarded, as for files.
  void write(const std::uint8_t*, std::size_t) override {}
  void close() override;
  std::string describe() const override { return text_; }
  bool silence_is_idle() const override { return true; }
  std::uint64_t dropped_messages() const override { return dropped_; }

 private:
  static void on_connect(mosquitto*, void* self, int rc);
  static void on_subscribe(mosquitto*, void* self, int mid, int qos_count, const int* granted);
  static void on_message(mosquitto*, void* self, const mosquitto_message* m);
  static void on_disconnect(mosquitto*, void* self, int rc);
  // Runs the network loop until `done` or the deadline; throws TransportError on a loop error.
  template <class Done>
  void loop_until(Done done, std::chrono::steady_clock::time_point deadline, const char* what);

  MqttSettings settings_;
  std::string text_;
  mosquitto* mosq_ = nullptr;
  int connack_ = -1;         // the broker's CONNACK code, -1 before it came
  bool subscribed_ = false;  // SUBACK came, with the subscription granted
  int granted_qos_ = -1;
  bool lost_ = false;        // the broker went away after the connection was up
  int lost_rc_ = 0;
  std::string pending_;      // payload bytes not yet read
  std::size_t pending_at_ = 0;
  std::uint64_t dropped_ = 0;
};

}  // namespace uwbfuse::drivers::transport
