// Transport addresses: every form users write, and errors that name what is wrong.
#include <catch2/catch.hpp>

#include "drivers/transport/backoff.h"
#include "drivers/transport/transport_spec.h"

namespace tp = uwbfuse::drivers::transport;

namespace {
std::string error_of(const std::string& text) {
  try {
    tp::parse_transport_spec(text);
  } catch (const tp::TransportError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("serial addresses carry the line settings") {
  const auto s = tp::parse_transport_spec("serial:/dev/ttyACM0?baud=921600&bits=7&parity=even&stop=2&flow=rtscts");
  CHECK(s.kind == tp::TransportSpec::Kind::Serial);
  CHECK(s.serial.device == "/dev/ttyACM0");
  CHECK(s.serial.baud == 921600);
  CHECK(s.serial.bits == 7);
  CHECK(s.serial.parity == tp::Parity::Even);
  CHECK(s.serial.stop == 2);
  CHECK(s.serial.flow == tp::FlowControl::RtsCts);
  const auto d = tp::parse_transport_spec("serial:/dev/serial/by-id/usb-SEGGER_J-Link_000760000000-if00");
  CHECK(d.serial.device == "/dev/serial/by-id/usb-SEGGER_J-Link_000760000000-if00");
  CHECK(d.serial.baud == 115200);  // the TREK1000's and SC-AHRS's default
  CHECK(d.serial.bits == 8);
  CHECK(d.serial.parity == tp::Parity::None);
  CHECK(d.serial.stop == 1);
}

TEST_CASE("tcp, file and stdin addresses") {
  const auto t = tp::parse_transport_spec("tcp://127.0.0.1:9001");
  CHECK(t.kind == tp::TransportSpec::Kind::Tcp);
  CHECK(t.tcp.host == "127.0.0.1");
  CHECK(t.tcp.port == 9001);
  CHECK(tp::parse_transport_spec("tcp://[::1]:4000").tcp.host == "::1");
  const auto f = tp::parse_transport_spec("file:/tmp/a b.bin?rate=11520");
  CHECK(f.kind == tp::TransportSpec::Kind::File);
  CHECK(f.file.path == "/tmp/a b.bin");
  CHECK(f.file.rate_bytes_per_s == 11520.0);
  CHECK(tp::parse_transport_spec("file:x.bin").file.rate_bytes_per_s == 0.0);
  CHECK_FALSE(tp::parse_transport_spec("file:x.bin").file.pace_by_device_time);
  const auto paced = tp::parse_transport_spec("file:x.bin?pace=device&speed=2.5");
  CHECK(paced.file.pace_by_device_time);
  CHECK(paced.file.pace_speed == 2.5);
  CHECK(tp::parse_transport_spec("file:x.bin?pace=device").file.pace_speed == 1.0);
  CHECK(tp::parse_transport_spec("stdin").kind == tp::TransportSpec::Kind::Stdin);
}

TEST_CASE("bad addresses name the part and what is accepted") {
  CHECK(error_of("usb:/dev/ttyACM0").find("expected serial:DEVICE") != std::string::npos);
  CHECK(error_of("serial:/dev/ttyACM0?baud=fast").find("baud must be a whole number") != std::string::npos);
  CHECK(error_of("serial:/dev/ttyACM0?bits=9").find("from 5 to 8") != std::string::npos);
  CHECK(error_of("serial:/dev/ttyACM0?parity=maybe").find("parity must be none, odd, even") != std::string::npos);
  CHECK(error_of("serial:/dev/ttyACM0?speed=9600").find("unknown serial option 'speed'") != std::string::npos);
  CHECK(error_of("serial:").find("no device") != std::string::npos);
  CHECK(error_of("tcp://host").find("tcp://HOST:PORT") != std::string::npos);
  CHECK(error_of("tcp://host:70000").find("port must be") != std::string::npos);
  CHECK(error_of("file:x?rate=-3").find("rate must be bytes per second") != std::string::npos);
  CHECK(error_of("file:x?loop=1").find("unknown file option 'loop'") != std::string::npos);
  CHECK(error_of("file:x?pace=bytes").find("pace must be 'device'") != std::string::npos);
  CHECK(error_of("file:x?pace=device&rate=10").find("not both") != std::string::npos);
  CHECK(error_of("file:x?speed=2").find("speed= goes with pace=device") != std::string::npos);
  CHECK(error_of("file:x?pace=device&speed=0").find("speed must be a factor above 0") != std::string::npos);
}

TEST_CASE("backoff doubles from the initial delay up to the cap and restarts after a success") {
  tp::Backoff b({0.5, 4.0, 2.0});
  CHECK(b.next_delay() == 0.5);
  CHECK(b.next_delay() == 1.0);
  CHECK(b.next_delay() == 2.0);
  CHECK(b.next_delay() == 4.0);
  CHECK(b.next_delay() == 4.0);
  b.reset();
  CHECK(b.next_delay() == 0.5);
}

TEST_CASE("mqtt addresses: broker, credentials, topic filter and options") {
  const auto m = tp::parse_transport_spec("mqtt://gw:s3cr%40t@broker.local:1884/dwm/node/+/uplink/location?qos=1&client_id=uwb-1");
  CHECK(m.kind == tp::TransportSpec::Kind::Mqtt);
  CHECK(m.mqtt.host == "broker.local");
  CHECK(m.mqtt.port == 1884);
  CHECK(m.mqtt.username == "gw");
  CHECK(m.mqtt.password == "s3cr@t");  // %40 is '@'
  CHECK(m.mqtt.topic == "dwm/node/+/uplink/location");
  CHECK(m.mqtt.qos == 1);
  CHECK(m.mqtt.client_id == "uwb-1");
  CHECK(m.mqtt.framing == tp::MqttFraming::Auto);
  // '#' is a topic wildcard here, not a URI fragment; the port defaults to MQTT's 1883.
  const auto all = tp::parse_transport_spec("mqtt://127.0.0.1/site/#?framing=raw");
  CHECK(all.mqtt.topic == "site/#");
  CHECK(all.mqtt.port == 1883);
  CHECK(all.mqtt.qos == 0);
  CHECK(all.mqtt.framing == tp::MqttFraming::Raw);
  CHECK(all.mqtt.username.empty());
  CHECK(tp::parse_transport_spec("mqtt://[::1]:1883/a?framing=line").mqtt.host == "::1");
  CHECK(tp::parse_transport_spec("mqtt://h:1/a%3Fb").mqtt.topic == "a?b");
}

TEST_CASE("bad mqtt addresses say what to write") {
  CHECK(error_of("mqtt://127.0.0.1:1883").find("no topic") != std::string::npos);
  CHECK(error_of("mqtt://127.0.0.1:1883/").find("no topic") != std::string::npos);
  CHECK(error_of("mqtt://127.0.0.1:1883/a/#/b").find("not a valid MQTT topic filter") != std::string::npos);
  CHECK(error_of("mqtt://127.0.0.1:1883/a+/b").find("not a valid MQTT topic filter") != std::string::npos);
  CHECK(error_of("mqtt://127.0.0.1:99999/a").find("port must be a whole number from 1 to 65535") != std::string::npos);
  CHECK(error_of("mqtt://127.0.0.1:1883/a?qos=2").find("qos must be a whole number from 0 to 1") != std::string::npos);
  CHECK(error_of("mqtt://127.0.0.1:1883/a?retain=1").find("unknown mqtt option 'retain'") != std::string::npos);
  CHECK(error_of("mqtt://127.0.0.1:1883/a?framing=lines").find("framing must be auto") != std::string::npos);
  CHECK(error_of("mqtt://:1883/a").find("no broker host") != std::string::npos);
  CHECK(error_of("mqtt://@h/a").find("empty user name") != std::string::npos);
  CHECK(error_of("mqtt://h/a%2").find("bad %-escape") != std::string::npos);
  CHECK(error_of("mqtt://h/a%-1").find("bad %-escape") != std::string::npos);
}

TEST_CASE("a broker to publish to takes no topic; passwords are not shown") {
  const auto b = tp::parse_mqtt_broker("mqtt://u:p@127.0.0.1:1883?client_id=site-a");
  CHECK(b.host == "127.0.0.1");
  CHECK(b.port == 1883);
  CHECK(b.client_id == "site-a");
  CHECK(b.password == "p");
  CHECK(tp::parse_mqtt_broker("mqtt://127.0.0.1:1883/").topic.empty());
  std::string why;
  try {
    tp::parse_mqtt_broker("mqtt://127.0.0.1:1883/uwbfuse");
  } catch (const tp::TransportError& e) {
    why = e.what();
  }
  CHECK(why.find("takes no topic") != std::string::npos);
  CHECK(tp::redacted_transport("mqtt://gw:s3cret@h:1883/a/+") == "mqtt://gw:***@h:1883/a/+");
  CHECK(tp::redacted_transport("mqtt://gw@h:1883/a") == "mqtt://gw@h:1883/a");
  CHECK(tp::redacted_transport("mqtt://h:1883/a@b") == "mqtt://h:1883/a@b");  // an '@' in the topic is no password
  CHECK(tp::redacted_transport("tcp://h:1") == "tcp://h:1");
}
