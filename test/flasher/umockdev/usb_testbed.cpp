#include "usb_testbed.hpp"

#include <cstdio>
#include <stdexcept>

namespace boomsense::flasher::testbed {
namespace {

const char* const kRootHub = "/devices/pci0000:00/0000:00:14.0/usb1";
const char* const kHub = "/devices/pci0000:00/0000:00:14.0/usb1/1-1";

// sysfs "descriptors": the device descriptor, then the configuration
// descriptor with its interfaces and endpoints (USB 2.0 section 9.6), as
// libusb reads it. Hubs: class 9, one interrupt endpoint.
const char* const kRootHubDescriptors =
    "12010002090001406B1D020006050302010109021900010100E0000904000001090000000705810304000C";
const char* const kHubDescriptors =
    "1201000209000140E305100632600001000109021900010100E0000904000001090000000705810301000C";
// Teensyduino USB serial: CDC ACM (interface 0 communication, interface 1
// data); strings 1 manufacturer, 2 product, 3 serial number.
// clang-format off
const char* const kTeensySerialDescriptors =
    "1201" "0002" "020000" "40"        // device: USB 2.0, class CDC, EP0 64 bytes
    "C016" "8304" "7502" "010203" "01"  // 16c0:0483, bcdDevice 2.75, strings 1 2 3, 1 configuration
    "0902" "4300" "02" "01" "00" "C0" "32"  // configuration 1: 67 bytes, 2 interfaces, 100 mA
    "0904" "00" "00" "01" "020201" "00"     // interface 0: CDC ACM, 1 endpoint
    "0524001001"                            // CDC header
    "0524010101"                            // call management
    "04240206"                              // ACM
    "0524060001"                            // union: 0 controls 1
    "0705" "82" "03" "1000" "40"            // endpoint 2 IN interrupt, 16 bytes
    "0904" "01" "00" "02" "0A0000" "00"     // interface 1: CDC data, 2 endpoints
    "0705" "03" "02" "4000" "00"            // endpoint 3 OUT bulk, 64 bytes
    "0705" "84" "02" "4000" "00";           // endpoint 4 IN bulk, 64 bytes
// HalfKay: one HID interface; string 1 serial number.
const char* const kHalfKayDescriptors =
    "1201" "0002" "000000" "40"             // device: USB 2.0, class per interface, EP0 64 bytes
    "C016" "7804" "7402" "000001" "01"      // 16c0:0478, bcdDevice 2.74, serial string 1
    "0902" "2200" "01" "01" "00" "C0" "32"  // configuration 1: 34 bytes, 1 interface
    "0904" "00" "00" "01" "030000" "00"     // interface 0: HID, 1 endpoint
    "0921" "1101" "00" "01" "22" "2000"     // HID 1.11, one report descriptor of 32 bytes
    "0705" "81" "03" "4000" "01";           // endpoint 1 IN interrupt, 64 bytes
// clang-format on

std::string devnode_of(int devnum) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "/dev/bus/usb/001/%03d", devnum);
  return buf;
}

}  // namespace

UsbTestbed::UsbTestbed() : testbed_(umockdev_testbed_new()) {
  char* root = umockdev_testbed_get_root_dir(testbed_);
  root_dir_ = root;
  g_free(root);
  add(std::string("P: ") + kRootHub +
      "\nN: bus/usb/001/001\nE: SUBSYSTEM=usb\nE: DEVTYPE=usb_device\nE: DRIVER=usb\n"
      "E: DEVNAME=/dev/bus/usb/001/001\nE: BUSNUM=001\nE: DEVNUM=001\n"
      "A: busnum=1\nA: devnum=1\nA: speed=480\nA: bConfigurationValue=1\nA: idVendor=1d6b\nA: idProduct=0002\n"
      "H: descriptors=" +
      kRootHubDescriptors + "\n");
  add(std::string("P: ") + kHub +
      "\nN: bus/usb/001/002\nE: SUBSYSTEM=usb\nE: DEVTYPE=usb_device\nE: DRIVER=usb\n"
      "E: DEVNAME=/dev/bus/usb/001/002\nE: BUSNUM=001\nE: DEVNUM=002\n"
      "A: busnum=1\nA: devnum=2\nA: speed=480\nA: bConfigurationValue=1\nA: idVendor=05e3\nA: idProduct=0610\n"
      "A: maxchild=7\nH: descriptors=" +
      kHubDescriptors + "\n");
}

UsbTestbed::~UsbTestbed() { g_object_unref(testbed_); }

void UsbTestbed::add(const std::string& record) {
  GError* error = nullptr;
  if (!umockdev_testbed_add_from_string(testbed_, record.c_str(), &error)) {
    const std::string what = error != nullptr ? error->message : "?";
    g_clear_error(&error);
    throw std::runtime_error("umockdev_testbed_add_from_string: " + what);
  }
}

void UsbTestbed::attach(const std::string& devnode, UsbdevfsDevice& device) {
  GError* error = nullptr;
  if (!umockdev_testbed_attach_ioctl(testbed_, devnode.c_str(), device.handler(), &error)) {
    const std::string what = error != nullptr ? error->message : "?";
    g_clear_error(&error);
    throw std::runtime_error("umockdev_testbed_attach_ioctl " + devnode + ": " + what);
  }
}

std::string UsbTestbed::usb_device_record(int hub_port, int devnum, uint16_t product_id, const std::string& usb_serial,
                                          const std::string& descriptors_hex) {
  char buf[1024];
  std::snprintf(buf, sizeof(buf),
                "P: %s/1-1.%d\nN: bus/usb/001/%03d\nE: SUBSYSTEM=usb\nE: DEVTYPE=usb_device\nE: DRIVER=usb\n"
                "E: DEVNAME=/dev/bus/usb/001/%03d\nE: BUSNUM=001\nE: DEVNUM=%03d\nE: PRODUCT=16c0/%x/274\n"
                "E: ID_SERIAL_SHORT=%s\n"
                "A: busnum=1\nA: devnum=%d\nA: devpath=1.%d\nA: speed=12\nA: bConfigurationValue=1\n"
                "A: idVendor=16c0\nA: idProduct=%04x\nA: serial=%s\nH: descriptors=%s\n",
                kHub, hub_port, devnum, devnum, devnum, product_id, usb_serial.c_str(), devnum, hub_port, product_id,
                usb_serial.c_str(), descriptors_hex.c_str());
  return buf;
}

PluggedDevice UsbTestbed::plug_serial(int hub_port, const std::string& usb_serial, UsbdevfsDevice& device) {
  const int devnum = next_devnum_++;
  const int tty = next_tty_++;  // a fresh name, as when the old one is still held open
  PluggedDevice d;
  d.devnode = devnode_of(devnum);
  d.syspath = std::string("/sys") + kHub + "/1-1." + std::to_string(hub_port);
  d.tty = "/dev/ttyACM" + std::to_string(tty);
  attach(d.devnode, device);  // before the node appears, so that no open() misses the handler
  const std::string iface = d.syspath.substr(4) + "/1-1." + std::to_string(hub_port);
  add(usb_device_record(hub_port, devnum, 0x0483, usb_serial, kTeensySerialDescriptors) + "\n" + "P: " + iface +
      ":1.0\nE: SUBSYSTEM=usb\nE: DEVTYPE=usb_interface\nE: DRIVER=cdc_acm\n"
      "A: bInterfaceNumber=00\nA: bInterfaceClass=02\n\n" +
      "P: " + iface + ":1.1\nE: SUBSYSTEM=usb\nE: DEVTYPE=usb_interface\nE: DRIVER=cdc_acm\n" +
      "A: bInterfaceNumber=01\nA: bInterfaceClass=0a\n\n" + "P: " + iface + ":1.0/tty/ttyACM" + std::to_string(tty) +
      "\nN: ttyACM" + std::to_string(tty) + "\nE: SUBSYSTEM=tty\nE: DEVNAME=/dev/ttyACM" + std::to_string(tty) +
      "\nA: dev=166:" + std::to_string(tty) + "\n");
  d.pty_master = umockdev_testbed_get_dev_fd(testbed_, d.tty.c_str());
  if (d.pty_master < 0) throw std::runtime_error("no pty for " + d.tty);
  if (before_announce_) before_announce_(d);
  // Parent first, as the kernel announces them.
  umockdev_testbed_uevent(testbed_, d.syspath.c_str(), "add");
  umockdev_testbed_uevent(testbed_, (d.syspath + "/1-1." + std::to_string(hub_port) + ":1.0").c_str(), "add");
  umockdev_testbed_uevent(testbed_, (d.syspath + "/1-1." + std::to_string(hub_port) + ":1.1").c_str(), "add");
  umockdev_testbed_uevent(
      testbed_, (d.syspath + "/1-1." + std::to_string(hub_port) + ":1.0/tty/ttyACM" + std::to_string(tty)).c_str(),
      "add");
  return d;
}

PluggedDevice UsbTestbed::plug_halfkay(int hub_port, const std::string& usb_serial, UsbdevfsDevice& device) {
  const int devnum = next_devnum_++;
  PluggedDevice d;
  d.devnode = devnode_of(devnum);
  d.syspath = std::string("/sys") + kHub + "/1-1." + std::to_string(hub_port);
  attach(d.devnode, device);
  const std::string iface = d.syspath.substr(4) + "/1-1." + std::to_string(hub_port);
  add(usb_device_record(hub_port, devnum, 0x0478, usb_serial, kHalfKayDescriptors) + "\n" + "P: " + iface +
      ":1.0\nE: SUBSYSTEM=usb\nE: DEVTYPE=usb_interface\nE: DRIVER=usbhid\n"
      "A: bInterfaceNumber=00\nA: bInterfaceClass=03\n");
  if (before_announce_) before_announce_(d);
  umockdev_testbed_uevent(testbed_, d.syspath.c_str(), "add");
  umockdev_testbed_uevent(testbed_, (d.syspath + "/1-1." + std::to_string(hub_port) + ":1.0").c_str(), "add");
  return d;
}

void UsbTestbed::unplug(const PluggedDevice& d) {
  // Children first, each announced while its sysfs entry still exists (the
  // uevent carries its properties), then removed with its class and bus links.
  const std::string port = d.syspath.substr(d.syspath.rfind('/') + 1);
  std::vector<std::string> paths;
  if (!d.tty.empty()) paths.push_back(d.syspath + "/" + port + ":1.0/tty/" + d.tty.substr(5));
  if (!d.tty.empty()) paths.push_back(d.syspath + "/" + port + ":1.1");
  paths.push_back(d.syspath + "/" + port + ":1.0");
  paths.push_back(d.syspath);
  for (const auto& p : paths) {
    umockdev_testbed_uevent(testbed_, p.c_str(), "remove");
    umockdev_testbed_remove_device(testbed_, p.c_str());
  }
  GError* error = nullptr;
  umockdev_testbed_detach_ioctl(testbed_, d.devnode.c_str(), &error);
  g_clear_error(&error);
}

}  // namespace boomsense::flasher::testbed
