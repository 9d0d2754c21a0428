#include "tslam/hal/devices/usb_monitor.hpp"

#include <algorithm>
#include <cstdio>

namespace tslam::hal::devices {

std::string usbIdText(std::uint16_t vendor_id, std::uint16_t product_id) {
  char text[16];
  std::snprintf(text, sizeof text, "%04x:%04x", vendor_id, product_id);
  return text;
}

UsbPresenceMonitor::UsbPresenceMonitor(UsbEnumerator& bus, std::vector<UsbDeviceId> wanted) : bus_(bus) {
  for (UsbDeviceId& id : wanted) devices_.push_back({std::move(id), std::nullopt, std::nullopt, false});
}

std::vector<UsbPresenceMonitor::Change> UsbPresenceMonitor::poll(Time now) {
  std::vector<UsbAttached> attached;
  try {
    attached = bus_.list();
    bus_error_.clear();
  } catch (const DeviceError& e) {
    bus_error_ = e.what();  // every device reads as absent, with the reason
  }
  std::vector<Change> changes;
  for (State& d : devices_) {
    const auto match = std::find_if(attached.begin(), attached.end(), [&](const UsbAttached& a) {
      return a.vendor_id == d.id.vendor_id && a.product_id == d.id.product_id;
    });
    std::optional<UsbAttached> where;
    if (match != attached.end()) where = *match;
    if (!d.polled || where.has_value() != d.where.has_value()) changes.push_back({d.id.name, where.has_value()});
    if (where) d.seen = now;
    d.where = where;
    d.polled = true;
  }
  return changes;
}

std::vector<StreamHealth> UsbPresenceMonitor::health() const {
  std::vector<StreamHealth> out;
  for (const State& d : devices_) {
    Health h;
    h.last_data = d.seen;
    const std::string id = d.id.name + " (" + usbIdText(d.id.vendor_id, d.id.product_id) + ")";
    if (d.where) {
      h.state = HealthState::ok;
      h.reason = "bus " + std::to_string(d.where->bus) + " address " + std::to_string(d.where->address);
    } else {
      h.state = HealthState::disconnected;
      h.reason = !d.polled             ? id + " not checked yet"
                 : !bus_error_.empty() ? id + " unknown: " + bus_error_
                 : d.seen              ? id + " unplugged"
                                       : id + " not found on any USB bus";
    }
    out.push_back({"usb:" + d.id.name, h});
  }
  return out;
}

}  // namespace tslam::hal::devices
