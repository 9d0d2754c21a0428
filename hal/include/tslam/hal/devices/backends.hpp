#pragma once
// Which backend serves each sensor stream, by name, and the settings of the
// real-device backends: the `backends` section of the configuration
// (plain fields; app/ maps them to YAML). "sim" streams come from the
// simulator; every other name is a live device merged by a DeviceSource.
#include <memory>
#include <string>
#include <vector>

#include "tslam/hal/devices/device_source.hpp"

namespace tslam::hal::devices {

struct CanBackendConfig {
  std::string slcan_port = "/dev/ttyACM0";  // serial-line CAN adapter (backend 'slcan')
  int slcan_baud = 115200;
  int bitrate = 500000;                      // CAN bit rate
  std::string socketcan_interface = "can0";  // backend 'socketcan'
  std::vector<double> node_ids{1, 2, 3, 4};  // CANopen node of each wheel, in wheel order
  double stale_timeout_s = 0.2;
  double cycle_window_s = 0.005;  // the frames of one drive cycle arrive within this
};

struct ImuSerialBackendConfig {
  std::string port = "/dev/ttyUSB0";  // backend 'xsens'
  int baud = 115200;
  double stale_timeout_s = 0.1;
};

struct Vlp16BackendConfig {
  std::string bind_address = "0.0.0.0";  // backend 'vlp16'
  int port = 2368;
  double cut_azimuth_deg = 0.0;
  int reorder_window_packets = 8;
  double stale_timeout_s = 0.3;
};

struct TumBackendConfig {
  std::string folder;  // backend 'tum': a TUM RGB-D sequence folder
  double fx = 517.3, fy = 516.5, cx = 318.6, cy = 255.3;
  double depth_factor = 5000.0;
  double max_time_difference_s = 0.02;
  bool paced = true;  // at the recording's rate, like a live camera
};

// backend 'realsense': a D4xx over the kernel's UVC driver (realsense_uvc.hpp).
// Its calibration is not read from the camera: intrinsics, extrinsics and
// depth scale are set here (e.g. from `rs-enumerate-devices -c`).
struct RealsenseBackendConfig {
  std::string depth_device = "/dev/video0";   // the Z16 node
  std::string colour_device = "/dev/video4";  // the YUYV/RGB24 node
  std::string colour_format = "yuyv";         // yuyv | rgb24
  int depth_width = 640, depth_height = 480;
  int colour_width = 640, colour_height = 480;
  int fps = 30;
  double depth_fx = 0, depth_fy = 0, depth_cx = 0, depth_cy = 0;  // pixels; 0: not set (an error)
  double colour_fx = 0, colour_fy = 0, colour_cx = 0, colour_cy = 0;
  double depth_scale_m = 0.001;  // metres per Z16 unit
  std::vector<double> T_colour_depth_xyz_rpy{0, 0, 0, 0, 0, 0};  // depth camera in the colour frame (m, rad)
  double pair_tolerance_s = 0.010;
  double stale_timeout_s = 0.5;
};

struct GpioBackendConfig {
  std::string chip = "gpiochip0";  // backend 'gpio' for the radiation probe
  int radiation_line = 17;
  double interval_s = 1.0;
  double uSv_h_per_cps = 0.01;  // the probe's calibration
};

// A live stream whose device hangs on USB (a USB serial adapter, the
// camera): its presence on the bus (libusb) decides its health and reopens
// it when it is plugged back in (usb_guard.hpp).
struct UsbLinkConfig {
  std::string stream;  // encoders | imu | lidar | camera | radiation
  std::string id;      // vendor:product in hex, as lsusb prints it: "2639:0300"
};

struct BackendsConfig {
  std::string encoders = "sim";   // sim | slcan | socketcan
  std::string imu = "sim";        // sim | xsens
  std::string lidar = "sim";      // sim | vlp16
  std::string camera = "sim";     // sim | tum | realsense
  std::string radiation = "sim";  // sim | gpio
  CanBackendConfig can;
  ImuSerialBackendConfig imu_serial;
  Vlp16BackendConfig vlp16;
  TumBackendConfig tum;
  RealsenseBackendConfig realsense;
  GpioBackendConfig gpio;
  double max_latency_s = 0.2;  // longest the merge waits for a quiet device
  std::vector<UsbLinkConfig> usb;
  double usb_poll_interval_s = 0.25;  // how often each USB-linked stream re-enumerates the bus
};

// The names each stream accepts, "sim" first.
const std::vector<std::string>& encoderBackends();
const std::vector<std::string>& imuBackends();
const std::vector<std::string>& lidarBackends();
const std::vector<std::string>& cameraBackends();
const std::vector<std::string>& radiationBackends();

// True when some stream is served by a live device.
bool usesDevices(const BackendsConfig& config);
// The live devices of every stream not served by "sim", merged, those named
// in `usb` behind their USB presence (libusb). Throws DeviceError for a
// backend this build lacks or a bad setting.
std::unique_ptr<DeviceSource> makeDeviceSource(const BackendsConfig& config);

}  // namespace tslam::hal::devices
