// The only file that calls libusb. Without it, enumeration says why.
#include "tslam/hal/devices/usb_monitor.hpp"

#if TSLAM_HAVE_LIBUSB
#include <libusb.h>
#endif

namespace tslam::hal::devices {

#if TSLAM_HAVE_LIBUSB

namespace {

class LibusbEnumerator final : public UsbEnumerator {
 public:
  LibusbEnumerator() {
    const int rc = libusb_init(&context_);
    if (rc != 0) throw DeviceError(std::string("usb: libusb cannot start (") + libusb_strerror(rc) + ")");
  }
  ~LibusbEnumerator() override { libusb_exit(context_); }
  LibusbEnumerator(const LibusbEnumerator&) = delete;
  LibusbEnumerator& operator=(const LibusbEnumerator&) = delete;

  std::vector<UsbAttached> list() override {
    libusb_device** devices = nullptr;
    const ssize_t n = libusb_get_device_list(context_, &devices);
    if (n < 0)
      throw DeviceError(std::string("usb: cannot list devices (") + libusb_strerror(static_cast<int>(n)) + ")");
    std::vector<UsbAttached> out;
    for (ssize_t i = 0; i < n; ++i) {
      libusb_device_descriptor descriptor{};
      if (libusb_get_device_descriptor(devices[i], &descriptor) != 0) continue;
      out.push_back({descriptor.idVendor, descriptor.idProduct, libusb_get_bus_number(devices[i]),
                     libusb_get_device_address(devices[i])});
    }
    libusb_free_device_list(devices, 1);
    return out;
  }

 private:
  libusb_context* context_ = nullptr;
};

}  // namespace

std::unique_ptr<UsbEnumerator> openLibusb() { return std::make_unique<LibusbEnumerator>(); }
bool haveLibusb() noexcept { return true; }

#else

std::unique_ptr<UsbEnumerator> openLibusb() {
  throw DeviceError("usb: tunnelslam was built without libusb (install libusb-1.0-0-dev, reconfigure)");
}
bool haveLibusb() noexcept { return false; }

#endif

}  // namespace tslam::hal::devices
