// `uwbfuse ports`: the serial ports this machine has, with USB VID:PID, manufacturer, product and
// serial number, so the user can tell which one is the TREK1000 anchor and which the IMU.
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "drivers/transport/serial_ports.h"
#include "server/cli/args.h"
#include "server/cli/commands.h"

namespace uwbfuse::cli {

int run_ports(std::vector<std::string> argv) {
  Args args(std::move(argv));
  args.finish();
  const auto ports = drivers::transport::list_serial_ports();
  if (ports.empty()) {
    std::printf("no serial ports found (plug the device in; USB CDC devices appear as /dev/ttyACM*, "
                "USB-UART bridges as /dev/ttyUSB*)\n");
    return 0;
  }
  for (const auto& p : ports) {
    std::printf("%s\n", p.name.c_str());
    if (!p.description.empty()) std::printf("  description:  %s\n", p.description.c_str());
    std::printf("  bus:          %s\n", p.bus.c_str());
    if (p.usb_vid >= 0) std::printf("  usb vid:pid:  %04x:%04x\n", p.usb_vid, p.usb_pid);
    if (!p.manufacturer.empty()) std::printf("  manufacturer: %s\n", p.manufacturer.c_str());
    if (!p.product.empty()) std::printf("  product:      %s\n", p.product.c_str());
    if (!p.serial_number.empty()) std::printf("  serial:       %s\n", p.serial_number.c_str());
  }
  // The hint names a USB port when there is one: the kit's anchor and the IMU are USB devices,
  // a native COM port (ttyS*) rarely is what the user plugged in.
  const auto usb = std::find_if(ports.begin(), ports.end(), [](const auto& p) { return p.bus == "usb"; });
  std::printf("use one as a source: uwbfuse serve --uwb trek1000@serial:%s\n",
              (usb != ports.end() ? *usb : ports.front()).name.c_str());
  return 0;
}

}  // namespace uwbfuse::cli
