#pragma once
// Transport addresses as users write them, parsed and checked:
//   serial:/dev/ttyACM0?baud=115200&bits=8&parity=none&stop=1&flow=none
//   tcp://HOST:PORT                       (ser2net and other serial-over-IP gateways)
//   mqtt://[USER[:PASS]@]HOST:PORT/TOPIC[?qos=0|1&client_id=ID&framing=auto|line|raw]
//                                         (each message's payload; TOPIC may hold + and #)
//   file:PATH[?rate=BYTES_PER_S]          (raw device bytes; no rate = as fast as possible)
//   file:PATH?pace=device[&speed=X]       (each message released at its own device timestamp,
//                                          X times real time; the live source does the pacing)
//   stdin
// Errors (TransportError) name the part that is wrong and say what is accepted.
#include <cstdint>
#include <memory>
#include <string>

#include "drivers/transport/transport.h"

namespace uwbfuse::drivers::transport {

enum class Parity { None, Odd, Even, Mark, Space };
enum class FlowControl { None, XonXoff, RtsCts, DtrDsr };

struct SerialSettings {
  std::string device;  // e.g. /dev/ttyACM0 or /dev/serial/by-id/... (symlinks resolved on each open)
  int baud = 115200;
  int bits = 8;  // 5..8
  Parity parity = Parity::None;
  int stop = 1;  // 1 or 2
  FlowControl flow = FlowControl::None;
};

struct TcpSettings {
  std::string host;
  std::uint16_t port = 0;
  int connect_timeout_ms = 2000;
};

// Whether each MQTT message's payload ends a line: gateways publish one device line (or JSONL
// recording lines) per message without its newline, and a line parser needs it; binary frames
// must pass untouched. auto: a newline is added to a payload that is all text and lacks one.
enum class MqttFraming { Auto, Line, Raw };

struct MqttSettings {
  std::string host;
  std::uint16_t port = 1883;
  std::string topic;  // a subscription filter: + and # allowed
  int qos = 0;        // 0 or 1
  std::string client_id;  // empty: the library makes one, and the session is clean
  std::string username, password;
  MqttFraming framing = MqttFraming::Auto;
  int connect_timeout_ms = 2000;
  int keepalive_s = 10;
};

struct FileSettings {
  std::string path;
  double rate_bytes_per_s = 0;  // 0 = as fast as the reader takes them
  // Released at the pace of the messages' own timestamps (the parser's device time): the bytes
  // are read at once, the source (server/pipeline/device_pacer.h) holds each message until due.
  bool pace_by_device_time = false;
  double pace_speed = 1.0;  // device seconds per wall-clock second
};

struct TransportSpec {
  enum class Kind { Serial, Tcp, Mqtt, File, Stdin } kind = Kind::Stdin;
  std::string text;  // as written
  SerialSettings serial;
  TcpSettings tcp;
  MqttSettings mqtt;
  FileSettings file;
};

TransportSpec parse_transport_spec(const std::string& text);
std::unique_ptr<Transport> make_transport(const TransportSpec& spec);
// A broker to publish to: mqtt://[USER[:PASS]@]HOST[:PORT][?client_id=ID] (no topic).
MqttSettings parse_mqtt_broker(const std::string& text);
// The address as it may be shown and stored: an MQTT password replaced by "***".
std::string redacted_transport(const std::string& text);

const char* to_string(Parity p);
const char* to_string(FlowControl f);
const char* to_string(MqttFraming f);

}  // namespace uwbfuse::drivers::transport
