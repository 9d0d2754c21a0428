#include "tslam/hal/devices/backends.hpp"

#include <algorithm>
#include <cmath>

#include "tslam/geometry/rotation.hpp"

#include "tslam/hal/devices/can_encoders.hpp"
#include "tslam/hal/devices/gpio.hpp"
#include "tslam/hal/devices/realsense_uvc.hpp"
#include "tslam/hal/devices/slcan.hpp"
#include "tslam/hal/devices/socketcan.hpp"
#include "tslam/hal/devices/tum_rgbd.hpp"
#include "tslam/hal/devices/usb_guard.hpp"
#include "tslam/hal/devices/vlp16_udp.hpp"
#include "tslam/hal/devices/xsens_imu.hpp"

namespace tslam::hal::devices {

namespace {

// The radiation probe together with the chip it reads.
class GpioRadiationProbe final : public RadiationProbe {
 public:
  GpioRadiationProbe(std::string chip, PulseCounterConfig config) : chip_name_(std::move(chip)), config_(config) {}
  std::string name() const override { return "gpio:" + chip_name_; }
  void open() override {
    chip_ = openGpiodChip(chip_name_);
    counter_ = std::make_unique<RadiationPulseCounter>(*chip_, config_);
    counter_->open();
  }
  ReadResult<RadiationReading> read(Duration timeout) override {
    if (counter_) return counter_->read(timeout);
    return {ReadStatus::disconnected, std::nullopt, "gpio " + chip_name_ + ": not open"};
  }
  Health health() const override {
    if (counter_) return counter_->health();
    Health h;
    h.reason = "gpio " + chip_name_ + ": not open";
    return h;
  }
  void close() override {
    counter_.reset();
    chip_.reset();
  }

 private:
  std::string chip_name_;
  PulseCounterConfig config_;
  std::unique_ptr<GpioChip> chip_;
  std::unique_ptr<RadiationPulseCounter> counter_;
};

std::unique_ptr<DeviceStream> encoders(const BackendsConfig& c) {
  CanEncoderConfig config;
  config.node_ids.clear();
  for (const double id : c.can.node_ids) config.node_ids.push_back(static_cast<int>(std::lround(id)));
  config.stale_timeout = fromSeconds(c.can.stale_timeout_s);
  config.cycle_window = fromSeconds(c.can.cycle_window_s);
  std::unique_ptr<CanBus> bus;
  if (c.encoders == "slcan")
    bus = std::make_unique<slcan::SlcanBus>(slcan::SlcanConfig{c.can.slcan_port, c.can.slcan_baud, c.can.bitrate});
  else
    bus = std::make_unique<SocketCanBus>(
        SocketCanConfig{c.can.socketcan_interface, {{codec::kTpdo1Base, 0x780}}});  // TPDO1 ids only
  try {
    return asStream<EncoderTicks>("encoders", std::make_unique<CanEncoderDevice>(std::move(bus), config));
  } catch (const std::invalid_argument& e) {
    throw DeviceError(std::string("backends.can: ") + e.what());
  }
}

std::unique_ptr<DeviceStream> imu(const BackendsConfig& c) {
  XsensImuConfig config;
  config.port = c.imu_serial.port;
  config.baud = c.imu_serial.baud;
  config.stale_timeout = fromSeconds(c.imu_serial.stale_timeout_s);
  return asStream<ImuSample>("imu", std::make_unique<XsensImuDevice>(config));
}

std::unique_ptr<DeviceStream> lidar(const BackendsConfig& c) {
  Vlp16UdpConfig config;
  config.bind_address = c.vlp16.bind_address;
  config.port = c.vlp16.port;
  config.cut_azimuth_deg = c.vlp16.cut_azimuth_deg;
  config.reorder_window_packets = c.vlp16.reorder_window_packets;
  config.stale_timeout = fromSeconds(c.vlp16.stale_timeout_s);
  return asStream<LidarScan>("lidar", std::make_unique<Vlp16UdpLidar>(config));
}

std::unique_ptr<DeviceStream> realsense(const RealsenseBackendConfig& c) {
  RealsenseUvcConfig config;
  config.depth = {c.depth_device, codec::uvc::PixelFormat::z16, c.depth_width, c.depth_height, c.fps, 4};
  if (c.colour_format != "yuyv" && c.colour_format != "rgb24")
    throw DeviceError("backends.realsense.colour_format: '" + c.colour_format + "' (yuyv or rgb24)");
  const auto colour_format = c.colour_format == "yuyv" ? codec::uvc::PixelFormat::yuyv : codec::uvc::PixelFormat::rgb24;
  config.colour = {c.colour_device, colour_format, c.colour_width, c.colour_height, c.fps, 4};
  config.depth_intrinsics = {c.depth_width, c.depth_height, c.depth_fx, c.depth_fy, c.depth_cx, c.depth_cy, c.depth_scale_m};
  config.colour_intrinsics = {c.colour_width, c.colour_height, c.colour_fx, c.colour_fy, c.colour_cx, c.colour_cy,
                              c.depth_scale_m};
  config.T_colour_depth = geometry::poseFromXyzRpy(c.T_colour_depth_xyz_rpy);
  config.pair_tolerance = fromSeconds(c.pair_tolerance_s);
  config.stale_timeout = fromSeconds(c.stale_timeout_s);
  try {
    return asStream<RgbdFrame>("camera", std::make_unique<RealsenseUvcCamera>(config));
  } catch (const DeviceError& e) {
    throw DeviceError(std::string("backends.") + e.what());
  }
}

std::unique_ptr<DeviceStream> camera(const BackendsConfig& c) {
  if (c.camera == "realsense") return realsense(c.realsense);
  TumRgbdConfig config;
  config.folder = c.tum.folder;
  config.fx = c.tum.fx;
  config.fy = c.tum.fy;
  config.cx = c.tum.cx;
  config.cy = c.tum.cy;
  config.depth_factor = c.tum.depth_factor;
  config.max_time_difference_s = c.tum.max_time_difference_s;
  config.paced = c.tum.paced;
  if (config.folder.empty()) throw DeviceError("backends.tum.folder: empty (the TUM RGB-D sequence to read)");
  return asStream<RgbdFrame>("camera", std::make_unique<TumRgbdSequence>(config));
}

std::unique_ptr<DeviceStream> radiation(const BackendsConfig& c) {
  PulseCounterConfig config;
  config.line = static_cast<unsigned>(c.gpio.radiation_line);
  config.interval_s = c.gpio.interval_s;
  config.uSv_h_per_cps = c.gpio.uSv_h_per_cps;
  return asStream<RadiationReading>("radiation", std::make_unique<GpioRadiationProbe>(c.gpio.chip, config));
}

void checkChoice(const std::string& stream, const std::string& value, const std::vector<std::string>& choices) {
  for (const std::string& c : choices)
    if (c == value) return;
  throw DeviceError("backends." + stream + ": unknown backend '" + value + "'");
}

}  // namespace

const std::vector<std::string>& encoderBackends() {
  static const std::vector<std::string> names{"sim", "slcan", "socketcan"};
  return names;
}
const std::vector<std::string>& imuBackends() {
  static const std::vector<std::string> names{"sim", "xsens"};
  return names;
}
const std::vector<std::string>& lidarBackends() {
  static const std::vector<std::string> names{"sim", "vlp16"};
  return names;
}
const std::vector<std::string>& cameraBackends() {
  static const std::vector<std::string> names{"sim", "tum", "realsense"};
  return names;
}
const std::vector<std::string>& radiationBackends() {
  static const std::vector<std::string> names{"sim", "gpio"};
  return names;
}

namespace {

// Wraps each stream named in c.usb in its USB presence guard (one libusb
// enumerator for all).
void guardUsbLinks(const BackendsConfig& c, std::vector<std::unique_ptr<DeviceStream>>& streams) {
  std::shared_ptr<UsbEnumerator> bus;
  for (std::size_t i = 0; i < c.usb.size(); ++i) {
    const std::string what = "backends.usb[" + std::to_string(i) + "]";
    const auto it =
        std::find_if(streams.begin(), streams.end(), [&](const auto& s) { return s->stream() == c.usb[i].stream; });
    if (it == streams.end())
      throw DeviceError(what + ": stream '" + c.usb[i].stream + "' is not served by a live device");
    const UsbDeviceId id = parseUsbId(c.usb[i].stream, c.usb[i].id, what + ".id");
    if (!bus) bus = std::make_shared<SharedUsbBus>(openLibusb());
    *it = std::make_unique<UsbGuardedStream>(std::move(*it), bus, id, fromSeconds(c.usb_poll_interval_s));
  }
}

}  // namespace

bool usesDevices(const BackendsConfig& c) {
  for (const std::string* name : {&c.encoders, &c.imu, &c.lidar, &c.camera, &c.radiation})
    if (*name != "sim") return true;
  return false;
}

std::unique_ptr<DeviceSource> makeDeviceSource(const BackendsConfig& c) {
  checkChoice("encoders", c.encoders, encoderBackends());
  checkChoice("imu", c.imu, imuBackends());
  checkChoice("lidar", c.lidar, lidarBackends());
  checkChoice("camera", c.camera, cameraBackends());
  checkChoice("radiation", c.radiation, radiationBackends());
  std::vector<std::unique_ptr<DeviceStream>> streams;
  if (c.encoders != "sim") streams.push_back(encoders(c));
  if (c.imu != "sim") streams.push_back(imu(c));
  if (c.lidar != "sim") streams.push_back(lidar(c));
  if (c.camera != "sim") streams.push_back(camera(c));
  if (c.radiation != "sim") streams.push_back(radiation(c));
  if (streams.empty()) throw DeviceError("backends: every stream is 'sim': no live device to open");
  guardUsbLinks(c, streams);
  DeviceSourceConfig merge;
  merge.max_latency = fromSeconds(c.max_latency_s);
  return std::make_unique<DeviceSource>(std::move(streams), merge);
}

}  // namespace tslam::hal::devices
