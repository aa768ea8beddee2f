// A umockdev test bed shaped like a PC with a 7-port USB 2.0 hub: root hub
// usb1 (1d6b:0002), hub 1-1, and Teensy 3.2s at 1-1.1 ... 1-1.7, either as
// Teensyduino USB serial (usb_device, its two CDC ACM interfaces, the tty
// under interface 0, backed by a pty) or as HalfKay (usb_device with a HID
// interface). Devices are plugged and unplugged with the uevents libusb's
// hotplug monitor and the udev rules would see.
//
// The program under test must run with libumockdev-preload.so and
// $UMOCKDEV_DIR (set by the constructor); so must this process, because the
// uevent sender looks the device up through libudev.
#pragma once

#include <umockdev.h>

#include <functional>
#include <string>

#include "usbdevfs_device.hpp"

namespace boomsense::flasher::testbed {

struct PluggedDevice {
  std::string syspath;  // /sys/devices/.../1-1.N
  std::string devnode;  // /dev/bus/usb/001/DDD
  std::string tty;      // /dev/ttyACMk (serial mode only)
  int pty_master = -1;  // the test's end of the tty (owned by the test bed)
};

class UsbTestbed {
 public:
  UsbTestbed();
  ~UsbTestbed();
  UsbTestbed(const UsbTestbed&) = delete;
  UsbTestbed& operator=(const UsbTestbed&) = delete;

  std::string root_dir() const { return root_dir_; }

  // hub_port 1..7; device answers the usbdevfs ioctls on the new node.
  PluggedDevice plug_serial(int hub_port, const std::string& usb_serial, UsbdevfsDevice& device);
  PluggedDevice plug_halfkay(int hub_port, const std::string& usb_serial, UsbdevfsDevice& device);
  void unplug(const PluggedDevice& device);
  // Called when a device's entries and nodes exist, before the add uevents
  // sent here. (add_from_string() in umockdev 0.17.16 has sent one per
  // device already, while the entries were incomplete: libusb ignores the
  // duplicates, and may have opened the node in between.)
  void set_before_announce(std::function<void(const PluggedDevice&)> hook) { before_announce_ = std::move(hook); }

 private:
  void add(const std::string& record);
  void attach(const std::string& devnode, UsbdevfsDevice& device);
  std::string usb_device_record(int hub_port, int devnum, uint16_t product_id, const std::string& usb_serial,
                                const std::string& descriptors_hex);

  UMockdevTestbed* testbed_ = nullptr;
  std::string root_dir_;
  int next_devnum_ = 3;  // 1: root hub, 2: hub
  int next_tty_ = 0;
  std::function<void(const PluggedDevice&)> before_announce_;
};

}  // namespace boomsense::flasher::testbed
