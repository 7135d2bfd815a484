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
