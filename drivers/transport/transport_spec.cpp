#include "drivers/transport/transport_spec.h"

#include <mosquitto.h>

#include <charconv>
#include <cmath>
#include <string_view>
#include <utility>
#include <vector>

#include "drivers/transport/file_transport.h"
#include "drivers/transport/mqtt_transport.h"
#include "drivers/transport/serial_transport.h"
#include "drivers/transport/stdin_transport.h"
#include "drivers/transport/tcp_transport.h"

namespace uwbfuse::drivers::transport {

namespace {

constexpr const char* kForms =
    "expected serial:DEVICE[?baud=N&bits=5..8&parity=none|odd|even|mark|space&stop=1|2&flow=none|xonxoff|"
    "rtscts|dtrdsr], tcp://HOST:PORT, mqtt://[USER[:PASS]@]HOST[:PORT]/TOPIC[?qos=0|1&client_id=ID&framing=auto|line|raw], "
    "file:PATH[?rate=BYTES_PER_S | ?pace=device[&speed=X]] or stdin";

[[noreturn]] void fail(const std::string& text, const std::string& why) {
  throw TransportError("transport '" + text + "': " + why);
}

// "a=1&b=2" -> pairs; every key must be taken by the caller (the rest are reported as unknown).
std::vector<std::pair<std::string, std::string>> split_query(const std::string& text, std::string_view query) {
  std::vector<std::pair<std::string, std::string>> out;
  while (!query.empty()) {
    const auto amp = query.find('&');
    const std::string_view item = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view{} : query.substr(amp + 1);
    if (item.empty()) continue;
    const auto eq = item.find('=');
    if (eq == std::string_view::npos || eq == 0) fail(text, "option '" + std::string(item) + "' should be NAME=VALUE");
    out.emplace_back(std::string(item.substr(0, eq)), std::string(item.substr(eq + 1)));
  }
  return out;
}

long parse_int(const std::string& text, const std::string& key, const std::string& value, long min, long max) {
  long v = 0;
  auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
  if (ec != std::errc() || end != value.data() + value.size() || v < min || v > max)
    fail(text, key + " must be a whole number from " + std::to_string(min) + " to " + std::to_string(max) +
                   ", got '" + value + "'");
  return v;
}

TransportSpec parse_serial(const std::string& text, std::string_view rest) {
  TransportSpec spec;
  spec.kind = TransportSpec::Kind::Serial;
  const auto q = rest.find('?');
  spec.serial.device = std::string(rest.substr(0, q));
  if (spec.serial.device.empty()) fail(text, "no device: write serial:/dev/ttyACM0 (see `uwbfuse ports`)");
  if (q == std::string_view::npos) return spec;
  for (const auto& [key, value] : split_query(text, rest.substr(q + 1))) {
    if (key == "baud") {
      spec.serial.baud = static_cast<int>(parse_int(text, "baud", value, 50, 4000000));
    } else if (key == "bits") {
      spec.serial.bits = static_cast<int>(parse_int(text, "bits", value, 5, 8));
    } else if (key == "stop") {
      spec.serial.stop = static_cast<int>(parse_int(text, "stop", value, 1, 2));
    } else if (key == "parity") {
      if (value == "none") spec.serial.parity = Parity::None;
      else if (value == "odd") spec.serial.parity = Parity::Odd;
      else if (value == "even") spec.serial.parity = Parity::Even;
      else if (value == "mark") spec.serial.parity = Parity::Mark;
      else if (value == "space") spec.serial.parity = Parity::Space;
      else fail(text, "parity must be none, odd, even, mark or space, got '" + value + "'");
    } else if (key == "flow") {
      if (value == "none") spec.serial.flow = FlowControl::None;
      else if (value == "xonxoff") spec.serial.flow = FlowControl::XonXoff;
      else if (value == "rtscts") spec.serial.flow = FlowControl::RtsCts;
      else if (value == "dtrdsr") spec.serial.flow = FlowControl::DtrDsr;
      else fail(text, "flow must be none, xonxoff, rtscts or dtrdsr, got '" + value + "'");
    } else {
      fail(text, "unknown serial option '" + key + "' (accepted: baud, bits, parity, stop, flow)");
    }
  }
  return spec;
}

TransportSpec parse_tcp(const std::string& text, std::string_view rest) {
  TransportSpec spec;
  spec.kind = TransportSpec::Kind::Tcp;
  if (rest.find_first_of("/?") != std::string_view::npos) fail(text, "expected tcp://HOST:PORT with nothing after the port");
  const auto colon = rest.rfind(':');
  if (colon == std::string_view::npos || colon == 0) fail(text, "expected tcp://HOST:PORT, e.g. tcp://127.0.0.1:9001");
  std::string host(rest.substr(0, colon));
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  spec.tcp.host = host;
  spec.tcp.port = static_cast<std::uint16_t>(parse_int(text, "port", std::string(rest.substr(colon + 1)), 1, 65535));
  return spec;
}

// %XX escapes (a '?' or '@' in a topic, user or password); anything else is kept as written.
std::string percent_decoded(const std::string& text, std::string_view s, const char* what) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '%') {
      out.push_back(s[i]);
      continue;
    }
    unsigned v = 0;
    if (i + 2 >= s.size() || std::from_chars(s.data() + i + 1, s.data() + i + 3, v, 16).ptr != s.data() + i + 3)
      fail(text, std::string("bad %-escape in the ") + what + ": write %XX with two hex digits (%23 for #, %3F for ?)");
    out.push_back(static_cast<char>(v));
    i += 2;
  }
  return out;
}

// A source's address (a topic to subscribe to) or, with `topic_required` false, a broker to
// publish to (mqtt://HOST:PORT, a topic is refused there).
MqttSettings parse_mqtt(const std::string& text, std::string_view rest, bool topic_required) {
  MqttSettings m;
  const auto slash = rest.find_first_of(topic_required ? "/" : "/?");
  if (slash == std::string_view::npos && topic_required)
    fail(text, "no topic: write mqtt://HOST:PORT/TOPIC, e.g. mqtt://127.0.0.1:1883/gateway/+/uwb");
  std::string_view authority = rest.substr(0, slash);
  std::string_view path = slash == std::string_view::npos ? std::string_view{} : rest.substr(slash + (rest[slash] == '/'));
  if (const auto at = authority.rfind('@'); at != std::string_view::npos) {
    const std::string_view userinfo = authority.substr(0, at);
    authority = authority.substr(at + 1);
    const auto colon = userinfo.find(':');
    m.username = percent_decoded(text, userinfo.substr(0, colon), "user name");
    if (colon != std::string_view::npos) m.password = percent_decoded(text, userinfo.substr(colon + 1), "password");
    if (m.username.empty()) fail(text, "an empty user name before '@': write USER[:PASS]@HOST or drop the '@'");
  }
  std::string host;
  std::string_view port_text;
  if (!authority.empty() && authority.front() == '[') {
    const auto close = authority.find(']');
    if (close == std::string_view::npos) fail(text, "an IPv6 address needs its closing ']'");
    host = std::string(authority.substr(1, close - 1));
    if (close + 1 < authority.size()) {
      if (authority[close + 1] != ':') fail(text, "expected ':PORT' after the IPv6 address");
      port_text = authority.substr(close + 2);
    }
  } else {
    const auto colon = authority.rfind(':');
    host = std::string(authority.substr(0, colon));
    if (colon != std::string_view::npos) port_text = authority.substr(colon + 1);
  }
  if (host.empty()) fail(text, "no broker host: write mqtt://HOST:PORT/TOPIC");
  m.host = host;
  if (!port_text.empty()) m.port = static_cast<std::uint16_t>(parse_int(text, "port", std::string(port_text), 1, 65535));
  const auto q = path.find('?');
  m.topic = percent_decoded(text, path.substr(0, q), "topic");
  if (!topic_required && !m.topic.empty())
    fail(text, "a broker to publish to takes no topic (uwbfuse publishes under uwbfuse/SITE/): write mqtt://HOST:PORT");
  if (topic_required && m.topic.empty()) fail(text, "no topic after the broker: write mqtt://HOST:PORT/TOPIC");
  if (topic_required && mosquitto_sub_topic_check(m.topic.c_str()) != MOSQ_ERR_SUCCESS)
    fail(text, "'" + m.topic + "' is not a valid MQTT topic filter (+ must fill a whole level, # must be the last one)");
  if (q == std::string_view::npos) return m;
  for (const auto& kv : split_query(text, path.substr(q + 1))) {
    const std::string& key = kv.first;
    const std::string& value = kv.second;
    if (key == "qos" && topic_required) {
      m.qos = static_cast<int>(parse_int(text, "qos", value, 0, 1));
    } else if (key == "client_id") {
      m.client_id = percent_decoded(text, value, "client_id");
      if (m.client_id.empty() || m.client_id.size() > 65535) fail(text, "client_id must be 1 to 65535 characters");
    } else if (key == "framing" && topic_required) {
      if (value == "auto") m.framing = MqttFraming::Auto;
      else if (value == "line") m.framing = MqttFraming::Line;
      else if (value == "raw") m.framing = MqttFraming::Raw;
      else fail(text, "framing must be auto (a newline after each text payload without one), line or raw, got '" + value + "'");
    } else {
      fail(text, "unknown mqtt option '" + key + "' (accepted: " + (topic_required ? "qos, client_id, framing" : "client_id") + ")");
    }
  }
  return m;
}

TransportSpec parse_file(const std::string& text, std::string_view rest) {
  TransportSpec spec;
  spec.kind = TransportSpec::Kind::File;
  const auto q = rest.find('?');
  spec.file.path = std::string(rest.substr(0, q));
  if (spec.file.path.empty()) fail(text, "no path: write file:PATH");
  if (q == std::string_view::npos) return spec;
  bool speed_given = false;
  for (const auto& kv : split_query(text, rest.substr(q + 1))) {
    // Named references, not a structured binding: clang 14 (the fuzz build) cannot capture those.
    const std::string& key = kv.first;
    const std::string& value = kv.second;
    auto number = [&](double max, const char* what) {
      double r = 0;
      auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), r);
      if (ec != std::errc() || end != value.data() + value.size() || !std::isfinite(r) || r <= 0 || r > max)
        fail(text, key + " must be " + what + ", got '" + value + "'");
      return r;
    };
    if (key == "rate") {
      spec.file.rate_bytes_per_s = number(1e9, "bytes per second, a number above 0 and at most 1e9");
    } else if (key == "pace") {
      if (value != "device") fail(text, "pace must be 'device' (play at the pace of the messages' own timestamps), got '" + value + "'");
      spec.file.pace_by_device_time = true;
    } else if (key == "speed") {
      spec.file.pace_speed = number(1000, "a factor above 0 and at most 1000 (2 = twice real time)");
      speed_given = true;
    } else {
      fail(text, "unknown file option '" + key + "' (accepted: rate, pace, speed)");
    }
  }
  if (spec.file.pace_by_device_time && spec.file.rate_bytes_per_s > 0)
    fail(text, "give either rate= (a byte rate) or pace=device (the messages' timestamps), not both");
  if (speed_given && !spec.file.pace_by_device_time) fail(text, "speed= goes with pace=device");
  return spec;
}

}  // namespace

TransportSpec parse_transport_spec(const std::string& text) {
  const std::string_view s(text);
  TransportSpec spec;
  if (s == "stdin" || s == "-") {
    spec.kind = TransportSpec::Kind::Stdin;
  } else if (s.rfind("serial:", 0) == 0) {
    spec = parse_serial(text, s.substr(7));
  } else if (s.rfind("tcp://", 0) == 0) {
    spec = parse_tcp(text, s.substr(6));
  } else if (s.rfind("mqtt://", 0) == 0) {
    spec.kind = TransportSpec::Kind::Mqtt;
    spec.mqtt = parse_mqtt(text, s.substr(7), true);
  } else if (s.rfind("file:", 0) == 0) {
    spec = parse_file(text, s.substr(5));
  } else {
    fail(text, kForms);
  }
  spec.text = text;
  return spec;
}

std::unique_ptr<Transport> make_transport(const TransportSpec& spec) {
  switch (spec.kind) {
    case TransportSpec::Kind::Serial: return std::make_unique<SerialTransport>(spec.serial, spec.text);
    case TransportSpec::Kind::Tcp: return std::make_unique<TcpTransport>(spec.tcp, spec.text);
    case TransportSpec::Kind::Mqtt: return std::make_unique<MqttTransport>(spec.mqtt, redacted_transport(spec.text));
    case TransportSpec::Kind::File: return std::make_unique<FileTransport>(spec.file, spec.text);
    case TransportSpec::Kind::Stdin: return std::make_unique<StdinTransport>();
  }
  return nullptr;
}

MqttSettings parse_mqtt_broker(const std::string& text) {
  if (text.rfind("mqtt://", 0) != 0) fail(text, "expected mqtt://[USER[:PASS]@]HOST[:PORT][?client_id=ID]");
  return parse_mqtt(text, std::string_view(text).substr(7), false);
}

std::string redacted_transport(const std::string& text) {
  if (text.rfind("mqtt://", 0) != 0) return text;
  const auto slash = text.find('/', 7);
  const auto at = text.rfind('@', slash);
  if (at == std::string::npos || at < 7) return text;
  const auto colon = text.find(':', 7);
  if (colon == std::string::npos || colon > at) return text;
  return text.substr(0, colon + 1) + "***" + text.substr(at);
}

const char* to_string(MqttFraming f) {
  switch (f) {
    case MqttFraming::Auto: return "auto";
    case MqttFraming::Line: return "line";
    case MqttFraming::Raw: return "raw";
  }
  return "?";
}

const char* to_string(Parity p) {
  switch (p) {
    case Parity::None: return "none";
    case Parity::Odd: return "odd";
    case Parity::Even: return "even";
    case Parity::Mark: return "mark";
    case Parity::Space: return "space";
  }
  return "?";
}

const char* to_string(FlowControl f) {
  switch (f) {
    case FlowControl::None: return "none";
    case FlowControl::XonXoff: return "xonxoff";
    case FlowControl::RtsCts: return "rtscts";
    case FlowControl::DtrDsr: return "dtrdsr";
  }
  return "?";
}

}  // namespace uwbfuse::drivers::transport
