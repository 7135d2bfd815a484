#include "drivers/transport/serial_ports.h"

#include <libserialport.h>

#include "drivers/transport/transport.h"

namespace uwbfuse::drivers::transport {

namespace {
std::string text_or_empty(const char* s) { return s ? s : ""; }
}  // namespace

std::vector<SerialPortInfo> list_serial_ports() {
  sp_port** ports = nullptr;
  if (sp_list_ports(&ports) != SP_OK) {
    char* msg = sp_last_error_message();
    const std::string why = msg ? msg : "unknown error";
    sp_free_error_message(msg);
    throw TransportError("cannot list serial ports: " + why +
                         " (libserialport reads /sys/class/tty: is sysfs mounted, or is this a container without it?)");
  }
  std::vector<SerialPortInfo> out;
  for (int i = 0; ports[i]; ++i) {
    sp_port* p = ports[i];
    SerialPortInfo info;
    info.name = text_or_empty(sp_get_port_name(p));
    info.description = text_or_empty(sp_get_port_description(p));
    switch (sp_get_port_transport(p)) {
      case SP_TRANSPORT_USB: {
        info.bus = "usb";
        int vid = -1, pid = -1;
        if (sp_get_port_usb_vid_pid(p, &vid, &pid) == SP_OK) info.usb_vid = vid, info.usb_pid = pid;
        info.manufacturer = text_or_empty(sp_get_port_usb_manufacturer(p));
        info.product = text_or_empty(sp_get_port_usb_product(p));
        info.serial_number = text_or_empty(sp_get_port_usb_serial(p));
        break;
      }
      case SP_TRANSPORT_BLUETOOTH: info.bus = "bluetooth"; break;
      default: info.bus = "native"; break;
    }
    out.push_back(std::move(info));
  }
  sp_free_port_list(ports);
  return out;
}

}  // namespace uwbfuse::drivers::transport
