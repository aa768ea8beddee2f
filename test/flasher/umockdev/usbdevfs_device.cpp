#include "usbdevfs_device.hpp"

#include <linux/usbdevice_fs.h>
#include <sys/ioctl.h>

#include <cerrno>
#include <cstddef>
#include <cstring>

namespace boomsense::flasher::testbed {
namespace {

bool is(gulong request, unsigned long code) { return request == code; }

void put_int(UMockdevIoctlData* data, size_t offset, int value) {
  uint8_t bytes[sizeof(int)];
  std::memcpy(bytes, &value, sizeof(int));
  umockdev_ioctl_data_update(data, offset, bytes, static_cast<gint>(sizeof(int)));
}

}  // namespace

UsbdevfsDevice::UsbdevfsDevice() : handler_(umockdev_ioctl_base_new()) {
  signal_id_ = g_signal_connect_data(handler_, "handle-ioctl", reinterpret_cast<GCallback>(&UsbdevfsDevice::on_ioctl),
                                     this, nullptr, static_cast<GConnectFlags>(0));
}

UsbdevfsDevice::~UsbdevfsDevice() {
  g_signal_handler_disconnect(handler_, signal_id_);
  for (Urb& urb : urbs_) release(urb);
  g_object_unref(handler_);
}

bool UsbdevfsDevice::gone() {
  std::lock_guard<std::mutex> lock(mutex_);
  return gone_;
}

std::vector<unsigned long> UsbdevfsDevice::unhandled_requests() {
  std::lock_guard<std::mutex> lock(mutex_);
  return unhandled_;
}

size_t UsbdevfsDevice::string_descriptor(const std::vector<std::string>& strings, uint8_t index, uint8_t* out,
                                         size_t capacity) {
  std::vector<uint8_t> d;
  if (index == 0) {
    d = {4, 3, 0x09, 0x04};
  } else if (index <= strings.size()) {
    const std::string& s = strings[index - 1u];
    d.push_back(static_cast<uint8_t>(2 + 2 * s.size()));
    d.push_back(3);
    for (char c : s) {
      d.push_back(static_cast<uint8_t>(c));
      d.push_back(0);
    }
  }
  const size_t n = std::min(d.size(), capacity);
  std::memcpy(out, d.data(), n);
  return n;
}

gboolean UsbdevfsDevice::on_ioctl(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer self) {
  return static_cast<UsbdevfsDevice*>(self)->handle_ioctl(client) ? TRUE : FALSE;
}

bool UsbdevfsDevice::handle_ioctl(UMockdevIoctlClient* client) {
  const gulong request = umockdev_ioctl_client_get_request(client);
  UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
  std::lock_guard<std::mutex> lock(mutex_);
  if (gone_ && !is(request, USBDEVFS_REAPURBNDELAY) && !is(request, USBDEVFS_REAPURB)) {
    umockdev_ioctl_client_complete(client, -1, ENODEV);
    return true;
  }
  if (is(request, USBDEVFS_GET_CAPABILITIES)) {
    UMockdevIoctlData* caps = umockdev_ioctl_data_resolve(arg, 0, sizeof(uint32_t), nullptr);
    const uint32_t value =
        USBDEVFS_CAP_BULK_CONTINUATION | USBDEVFS_CAP_NO_PACKET_SIZE_LIM | USBDEVFS_CAP_REAP_AFTER_DISCONNECT;
    std::memcpy(caps->data, &value, sizeof(value));
    umockdev_ioctl_data_unref(caps);
    umockdev_ioctl_client_complete(client, 0, 0);
    return true;
  }
  if (is(request, USBDEVFS_CLAIMINTERFACE) || is(request, USBDEVFS_RELEASEINTERFACE) ||
      is(request, USBDEVFS_DISCONNECT_CLAIM) || is(request, USBDEVFS_IOCTL)) {
    umockdev_ioctl_client_complete(client, 0, 0);
    return true;
  }
  if (is(request, USBDEVFS_GETDRIVER)) {
    umockdev_ioctl_client_complete(client, -1, ENODATA);  // no kernel driver bound
    return true;
  }
  if (is(request, USBDEVFS_SUBMITURB)) {
    submit(client, arg);
    return true;
  }
  if (is(request, USBDEVFS_REAPURBNDELAY) || is(request, USBDEVFS_REAPURB)) {
    reap(client, arg);
    return true;
  }
  if (is(request, USBDEVFS_DISCARDURB)) {
    discard(client, arg);
    return true;
  }
  // Answered here: left to umockdev (return false), an ioctl on a node with
  // a handler ends the client's connection ("received EOF") in 0.17.16.
  unhandled_.push_back(request);
  umockdev_ioctl_client_complete(client, -1, ENOTTY);
  return true;
}

void UsbdevfsDevice::submit(UMockdevIoctlClient* client, UMockdevIoctlData* arg) {
  Urb urb;
  urb.urb = umockdev_ioctl_data_resolve(arg, 0, sizeof(usbdevfs_urb), nullptr);
  usbdevfs_urb header;
  std::memcpy(&header, urb.urb->data, sizeof(header));
  if (header.type != USBDEVFS_URB_TYPE_CONTROL || header.buffer_length < 8) {
    release(urb);
    umockdev_ioctl_client_complete(client, -1, EINVAL);  // the models have endpoint 0 only
    return;
  }
  urb.buffer = umockdev_ioctl_data_resolve(urb.urb, offsetof(usbdevfs_urb, buffer),
                                           static_cast<gsize>(header.buffer_length), nullptr);
  const uint8_t* b = urb.buffer->data;
  SetupPacket setup;
  setup.request_type = b[0];
  setup.request = b[1];
  setup.value = static_cast<uint16_t>(b[2] | (b[3] << 8));
  setup.index = static_cast<uint16_t>(b[4] | (b[5] << 8));
  setup.length = static_cast<uint16_t>(b[6] | (b[7] << 8));
  if (static_cast<size_t>(setup.length) + 8 > static_cast<size_t>(header.buffer_length)) {
    release(urb);
    umockdev_ioctl_client_complete(client, -1, EINVAL);
    return;
  }
  std::vector<uint8_t> data(setup.length);
  if (!setup.is_in()) std::memcpy(data.data(), b + 8, setup.length);
  urb.reply = control(setup, data.data());
  if (urb.reply.kind == ControlReply::Kind::kGone) {
    gone_ = true;
    release(urb);
    umockdev_ioctl_client_complete(client, -1, ENODEV);
    return;
  }
  if (setup.is_in()) {
    urb.in_data.assign(data.begin(),
                       data.begin() + static_cast<std::ptrdiff_t>(std::min<size_t>(urb.reply.in_length, data.size())));
    urb.actual_length = static_cast<int>(urb.in_data.size());
  } else {
    urb.actual_length = setup.length;
  }
  urb.ready = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                     std::chrono::duration<double>(urb.reply.delay_s));
  urbs_.push_back(std::move(urb));
  umockdev_ioctl_client_complete(client, 0, 0);
}

void UsbdevfsDevice::reap(UMockdevIoctlClient* client, UMockdevIoctlData* arg) {
  const auto now = std::chrono::steady_clock::now();
  for (auto it = urbs_.begin(); it != urbs_.end(); ++it) {
    Urb& urb = *it;
    int status = 0;
    int actual = 0;
    if (urb.discarded) {
      status = -ENOENT;
    } else if (gone_) {
      status = -ESHUTDOWN;
    } else if (urb.reply.kind == ControlReply::Kind::kNeverAnswer || urb.ready > now) {
      continue;
    } else if (urb.reply.kind == ControlReply::Kind::kStall) {
      status = -EPIPE;
    } else {
      actual = urb.actual_length;
      if (!urb.in_data.empty()) {
        umockdev_ioctl_data_update(urb.buffer, 8, urb.in_data.data(), static_cast<gint>(urb.in_data.size()));
      }
    }
    // The client learns which URB completed from the pointer written back.
    put_int(urb.urb, offsetof(usbdevfs_urb, status), status);
    put_int(urb.urb, offsetof(usbdevfs_urb, actual_length), actual);
    UMockdevIoctlData* slot = umockdev_ioctl_data_resolve(arg, 0, sizeof(void*), nullptr);
    umockdev_ioctl_data_set_ptr(slot, 0, urb.urb);
    umockdev_ioctl_data_unref(slot);
    release(urb);
    urbs_.erase(it);
    umockdev_ioctl_client_complete(client, 0, 0);
    return;
  }
  umockdev_ioctl_client_complete(client, -1, gone_ ? ENODEV : EAGAIN);
}

void UsbdevfsDevice::discard(UMockdevIoctlClient* client, UMockdevIoctlData* arg) {
  gulong address = 0;
  std::memcpy(&address, arg->data, sizeof(address));
  for (Urb& urb : urbs_) {
    if (urb.urb->client_addr == address && !urb.discarded) {
      urb.discarded = true;
      umockdev_ioctl_client_complete(client, 0, 0);
      return;
    }
  }
  umockdev_ioctl_client_complete(client, -1, EINVAL);
}

void UsbdevfsDevice::release(Urb& urb) {
  if (urb.buffer != nullptr) umockdev_ioctl_data_unref(urb.buffer);
  if (urb.urb != nullptr) umockdev_ioctl_data_unref(urb.urb);
  urb.buffer = urb.urb = nullptr;
}

}  // namespace boomsense::flasher::testbed
