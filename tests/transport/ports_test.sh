#!/usr/bin/env bash
# `uwbfuse ports` (lists ports with USB VID/PID, manufacturer, product and serial number)
# through the real libserialport, on a fake sysfs: sysfs_shim.c (preloaded) points
# libserialport's /sys/class/tty lookups at a tree built here in the shape the kernel gives it:
# a USB CDC TREK1000 (ttyACM0), a CP2102 USB-UART bridge (ttyUSB0, its USB device one level
# further up), a PNP COM port (ttyS0), and two ttys libserialport must skip: a virtual console
# (tty0) and a serial8250 placeholder with no UART behind it (ttyS1).
# usage: ports_test.sh UWBFUSE_BIN SYSFS_SHIM
set -euo pipefail
bin=$1
shim=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() {  # what-it-is expected actual
  if [ "$2" != "$3" ]; then
    printf 'FAIL: %s\n--- expected\n%s\n--- got\n%s\n' "$1" "$2" "$3"
    fail=1
  fi
}

# A USB device directory with the attribute files the kernel gives one.
usb_device() {  # dir busnum devnum idVendor idProduct manufacturer product serial
  mkdir -p "$1"
  printf '%s\n' "$2" >"$1/busnum"
  printf '%s\n' "$3" >"$1/devnum"
  printf '%s\n' "$4" >"$1/idVendor"
  printf '%s\n' "$5" >"$1/idProduct"
  printf '%s\n' "$6" >"$1/manufacturer"
  printf '%s\n' "$7" >"$1/product"
  printf '%s\n' "$8" >"$1/serial"
}
# class/tty/NAME -> ../../devices/DEVPATH/tty/NAME, whose device -> DEVICE_LINK (as sysfs has it).
tty() {  # root name devpath [device-link]
  local dir="$1/devices/$3/tty/$2"
  mkdir -p "$dir" "$1/class/tty"
  [ -z "${4:-}" ] || ln -s "$4" "$dir/device"
  ln -s "../../devices/$3/tty/$2" "$1/class/tty/$2"
}

sys=$tmp/sys
usb="pci0000:00/0000:00:14.0/usb1"
usb_device "$sys/devices/$usb/1-2" 1 7 0483 5740 STMicroelectronics TREK1000 DW0001
mkdir -p "$sys/devices/$usb/1-2/1-2:1.0"
tty "$sys" ttyACM0 "$usb/1-2/1-2:1.0" ../../../1-2:1.0
usb_device "$sys/devices/$usb/1-3" 1 9 10c4 ea60 "Silicon Labs" "CP2102 USB to UART Bridge Controller" 0001
mkdir -p "$sys/devices/$usb/1-3/1-3:1.0/ttyUSB0"
tty "$sys" ttyUSB0 "$usb/1-3/1-3:1.0/ttyUSB0" ../../../ttyUSB0
mkdir -p "$sys/devices/pnp0/00:04"
tty "$sys" ttyS0 "pnp0/00:04" ../../../00:04
tty "$sys" tty0 virtual
mkdir -p "$sys/devices/platform/serial8250"
tty "$sys" ttyS1 platform/serial8250 ../../../serial8250

run_ports() {  # fake-sysfs-root -> stdout in $tmp/out, exit status in $rc
  set +e
  UWBFUSE_FAKE_SYSFS=$1 LD_PRELOAD=$shim ASAN_OPTIONS=verify_asan_link_order=0 "$bin" ports >"$tmp/out" 2>"$tmp/err"
  rc=$?
  set -e
}
# libserialport 0.1.1 describes a USB port as "product - serial", any other as its name.
# The lines of one port's entry: its name line up to the next unindented line.
entry() { awk -v name="$1" '/^[^ ]/ { on = ($0 == name) } on' "$tmp/out"; }

run_ports "$sys"
check "exit status with ports" 0 "$rc"
check "stderr with ports" "" "$(cat "$tmp/err")"
check "ttyACM0 (USB CDC)" "/dev/ttyACM0
  description:  TREK1000 - DW0001
  bus:          usb
  usb vid:pid:  0483:5740
  manufacturer: STMicroelectronics
  product:      TREK1000
  serial:       DW0001" "$(entry /dev/ttyACM0)"
check "ttyUSB0 (USB-UART bridge)" "/dev/ttyUSB0
  description:  CP2102 USB to UART Bridge Controller - 0001
  bus:          usb
  usb vid:pid:  10c4:ea60
  manufacturer: Silicon Labs
  product:      CP2102 USB to UART Bridge Controller
  serial:       0001" "$(entry /dev/ttyUSB0)"
check "ttyS0 (native)" "/dev/ttyS0
  description:  ttyS0
  bus:          native" "$(entry /dev/ttyS0)"
check "the listed ports (virtual tty0 and UART-less ttyS1 skipped)" "/dev/ttyACM0
/dev/ttyS0
/dev/ttyUSB0" "$(grep '^/dev/' "$tmp/out" | sort)"
first_usb=$(grep -B2 '^  bus:          usb' "$tmp/out" | grep -m1 '^/dev/')
check "the hint names the first USB port listed (not the native ttyS0), last" \
  "use one as a source: uwbfuse serve --uwb trek1000@serial:$first_usb" "$(tail -n1 "$tmp/out")"

mkdir -p "$tmp/empty/class/tty"
run_ports "$tmp/empty"
check "exit status without ports" 0 "$rc"
check "advice without ports" "no serial ports found (plug the device in; USB CDC devices appear as /dev/ttyACM*, USB-UART bridges as /dev/ttyUSB*)" "$(cat "$tmp/out")"

run_ports "$tmp/no-sysfs"
check "exit status when /sys/class/tty cannot be read" 1 "$rc"
check "error when /sys/class/tty cannot be read" "uwbfuse ports: cannot list serial ports: No such file or directory (libserialport reads /sys/class/tty: is sysfs mounted, or is this a container without it?)" "$(cat "$tmp/err")"

exit $fail
