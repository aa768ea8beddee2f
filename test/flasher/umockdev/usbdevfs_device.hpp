// An emulated USB device behind a usbdevfs node (/dev/bus/usb/BBB/DDD) of a
// umockdev test bed. umockdev forwards every ioctl the program under test
// makes on the node to this handler (on umockdev's own thread); it answers
// the ones libusb issues on Linux: capabilities, claim/release, and the URBs
// a control transfer is made of (SUBMITURB, then REAPURBNDELAY until it is
// done, DISCARDURB when libusb's timeout cancels it). The control transfer
// itself is given to the model (control()), which decides what the device
// does: acknowledge after a delay, stall, never answer, or vanish.
#pragma once

#include <umockdev.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <vector>

namespace boomsense::flasher::testbed {

// USB 2.0 specification, section 9.3: the 8-byte SETUP packet.
struct SetupPacket {
  uint8_t request_type = 0;  // bit 7: device-to-host (IN)
  uint8_t request = 0;
  uint16_t value = 0;
  uint16_t index = 0;
  uint16_t length = 0;
  bool is_in() const { return (request_type & 0x80u) != 0; }
};

struct ControlReply {
  enum class Kind {
    kAck,          // status stage after delay_s
    kStall,        // STALL handshake: the URB completes with -EPIPE
    kNeverAnswer,  // NAKs forever: only libusb's timeout ends it
    kGone,         // unplugged: this and every later ioctl fails with ENODEV
  };
  Kind kind = Kind::kAck;
  size_t in_length = 0;  // bytes of data returned by an IN transfer
  double delay_s = 0.0;
};

class UsbdevfsDevice {
 public:
  UsbdevfsDevice();
  virtual ~UsbdevfsDevice();
  UsbdevfsDevice(const UsbdevfsDevice&) = delete;
  UsbdevfsDevice& operator=(const UsbdevfsDevice&) = delete;

  UMockdevIoctlBase* handler() { return handler_; }
  bool gone();
  // ioctl requests this device does not know (answered ENOTTY): none is
  // expected from libusb.
  std::vector<unsigned long> unhandled_requests();

 protected:
  // Called with mutex_ held, on umockdev's thread. `data` holds setup.length
  // bytes: the OUT data, or room for the IN data.
  virtual ControlReply control(const SetupPacket& setup, uint8_t* data) = 0;

  // A string descriptor (USB 2.0 section 9.6.7) for index, UTF-16LE; index
  // 0 is the language list (0x0409, English). 0 bytes if there is no such
  // string.
  static size_t string_descriptor(const std::vector<std::string>& strings, uint8_t index, uint8_t* out,
                                  size_t capacity);

  std::mutex mutex_;

 private:
  struct Urb {
    UMockdevIoctlData* urb = nullptr;     // the client's struct usbdevfs_urb (our reference)
    UMockdevIoctlData* buffer = nullptr;  // its buffer: SETUP + data
    std::vector<uint8_t> in_data;
    int actual_length = 0;
    ControlReply reply;
    std::chrono::steady_clock::time_point ready;
    bool discarded = false;
  };

  static gboolean on_ioctl(UMockdevIoctlBase* base, UMockdevIoctlClient* client, gpointer self);
  bool handle_ioctl(UMockdevIoctlClient* client);
  void submit(UMockdevIoctlClient* client, UMockdevIoctlData* arg);
  void reap(UMockdevIoctlClient* client, UMockdevIoctlData* arg);
  void discard(UMockdevIoctlClient* client, UMockdevIoctlData* arg);
  static void release(Urb& urb);

  UMockdevIoctlBase* handler_ = nullptr;
  gulong signal_id_ = 0;
  std::deque<Urb> urbs_;
  std::vector<unsigned long> unhandled_;
  bool gone_ = false;
};

}  // namespace boomsense::flasher::testbed
