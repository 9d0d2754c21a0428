// The `backends` section: which backend serves each stream, and the
// settings of the live-device backends (hal/devices/backends.hpp).
#include "tslam/app/config.hpp"

namespace tslam::app {

namespace {

void describe(ConfigVisitor& v, hal::devices::CanBackendConfig& c) {
  v.field("slcan_port", c.slcan_port, "tty of the serial-line CAN adapter (backend 'slcan')");
  v.field("slcan_baud", c.slcan_baud, "its serial rate (USB CDC adapters ignore it)", Range::between(9600, 4000000));
  v.field("bitrate", c.bitrate, "CAN bit rate (slcan: 10k, 20k, 50k, 100k, 125k, 250k, 500k, 800k or 1M)",
          Range::between(10000, 1000000));
  v.field("socketcan_interface", c.socketcan_interface, "SocketCAN interface (backend 'socketcan')");
  v.field("node_ids", c.node_ids, 0, "CANopen node id of each wheel drive, in wheel order (FL, FR, RL, RR)");
  v.field("stale_timeout_s", c.stale_timeout_s, "a drive silent this long makes the encoders stale", Range::positive());
  v.field("cycle_window_s", c.cycle_window_s,
          "the frames of one drive cycle arrive within this (well under the period)", Range::positive());
}

void describe(ConfigVisitor& v, hal::devices::ImuSerialBackendConfig& c) {
  v.field("port", c.port, "tty of the Xsens MT (backend 'xsens'); a /dev/serial/by-id name survives replugging");
  v.field("baud", c.baud, "serial rate configured on the MT", Range::between(9600, 4000000));
  v.field("stale_timeout_s", c.stale_timeout_s, "no sample for this long: the IMU is stale", Range::positive());
}

void describe(ConfigVisitor& v, hal::devices::Vlp16BackendConfig& c) {
  v.field("bind_address", c.bind_address, "IPv4 address to receive the VLP-16 data packets on (backend 'vlp16')");
  v.field("port", c.port, "UDP data port", Range::between(0, 65535));
  v.field("cut_azimuth_deg", c.cut_azimuth_deg, "azimuth where a rotation starts", Range::between(0, 360));
  v.field("reorder_window_packets", c.reorder_window_packets, "packets held back to undo reordering",
          Range::between(0, 1000));
  v.field("stale_timeout_s", c.stale_timeout_s, "no packet for this long: the LIDAR is stale", Range::positive());
}

void describe(ConfigVisitor& v, hal::devices::TumBackendConfig& c) {
  v.field("folder", c.folder, "TUM RGB-D sequence folder (rgb.txt, depth.txt; backend 'tum')");
  v.field("fx", c.fx, "focal length x (pixels)", Range::positive());
  v.field("fy", c.fy, "focal length y (pixels)", Range::positive());
  v.field("cx", c.cx, "principal point x (pixels)", Range::atLeast(0));
  v.field("cy", c.cy, "principal point y (pixels)", Range::atLeast(0));
  v.field("depth_factor", c.depth_factor, "depth image units per metre", Range::positive());
  v.field("max_time_difference_s", c.max_time_difference_s, "colour and depth paired when this close",
          Range::positive());
  v.field("paced", c.paced, "deliver at the recording's rate (true) or as fast as possible");
}

void describe(ConfigVisitor& v, hal::devices::RealsenseBackendConfig& c) {
  static const std::vector<std::string> colour_formats{"yuyv", "rgb24"};
  v.field("depth_device", c.depth_device, "V4L2 node of the depth stream (Z16); a /dev/v4l/by-id name survives replugging");
  v.field("colour_device", c.colour_device, "V4L2 node of the colour stream");
  v.choice("colour_format", c.colour_format, colour_formats, "colour pixel format on the wire");
  v.field("depth_width", c.depth_width, "depth stream width (pixels)", Range::between(1, 4096));
  v.field("depth_height", c.depth_height, "depth stream height (pixels)", Range::between(1, 4096));
  v.field("colour_width", c.colour_width, "colour stream width (pixels)", Range::between(1, 4096));
  v.field("colour_height", c.colour_height, "colour stream height (pixels)", Range::between(1, 4096));
  v.field("fps", c.fps, "frame rate requested of both streams", Range::between(1, 300));
  v.field("depth_fx", c.depth_fx, "depth focal length x (pixels; from the camera's calibration)", Range::atLeast(0));
  v.field("depth_fy", c.depth_fy, "depth focal length y (pixels)", Range::atLeast(0));
  v.field("depth_cx", c.depth_cx, "depth principal point x (pixels)", Range::atLeast(0));
  v.field("depth_cy", c.depth_cy, "depth principal point y (pixels)", Range::atLeast(0));
  v.field("colour_fx", c.colour_fx, "colour focal length x (pixels)", Range::atLeast(0));
  v.field("colour_fy", c.colour_fy, "colour focal length y (pixels)", Range::atLeast(0));
  v.field("colour_cx", c.colour_cx, "colour principal point x (pixels)", Range::atLeast(0));
  v.field("colour_cy", c.colour_cy, "colour principal point y (pixels)", Range::atLeast(0));
  v.field("depth_scale_m", c.depth_scale_m, "metres per Z16 depth unit", Range::positive());
  v.field("T_colour_depth_xyz_rpy", c.T_colour_depth_xyz_rpy, 6,
          "depth camera's pose in the colour camera's frame [x y z roll pitch yaw] (m, rad)");
  v.field("pair_tolerance_s", c.pair_tolerance_s, "depth and colour frames paired when this close",
          Range::positive());
  v.field("stale_timeout_s", c.stale_timeout_s, "no paired frame for this long: the camera is stale",
          Range::positive());
}

void describe(ConfigVisitor& v, hal::devices::GpioBackendConfig& c) {
  v.field("chip", c.chip, "GPIO chip of the radiation probe's pulse line (backend 'gpio')");
  v.field("radiation_line", c.radiation_line, "line offset of the probe's pulse output", Range::between(0, 1023));
  v.field("interval_s", c.interval_s, "one reading per interval", Range::positive());
  v.field("uSv_h_per_cps", c.uSv_h_per_cps, "calibration: dose rate per count per second", Range::positive());
}

void describe(ConfigVisitor& v, hal::devices::UsbLinkConfig& c) {
  v.choice("stream", c.stream, {"encoders", "imu", "lidar", "camera", "radiation"}, "the live stream on USB");
  v.field("id", c.id, "its USB vendor:product id in hex, as lsusb prints it (2639:0300)");
}

}  // namespace

void describe(ConfigVisitor& v, BackendsConfig& c) {
  namespace d = hal::devices;
  v.choice("encoders", c.encoders, d::encoderBackends(), "wheel encoder backend");
  v.choice("imu", c.imu, d::imuBackends(), "IMU backend");
  v.choice("lidar", c.lidar, d::lidarBackends(), "3D LIDAR backend");
  v.choice("camera", c.camera, d::cameraBackends(), "RGB-D camera backend");
  v.choice("radiation", c.radiation, d::radiationBackends(), "radiation probe backend");
  v.field("max_latency_s", c.max_latency_s, "longest the merge of live devices waits for a quiet one",
          Range::positive());
  listOf(v, "usb",
         "streams whose device hangs on USB: presence on the bus (libusb) is their health, and they are reopened "
         "when plugged back in",
         c.usb, [](ConfigVisitor& vv, hal::devices::UsbLinkConfig& link) { describe(vv, link); });
  v.field("usb_poll_interval_s", c.usb_poll_interval_s, "how often a USB-linked stream re-enumerates the bus",
          Range::positive());
  v.section("can", "wheel drives on CAN (encoders: slcan | socketcan)", [&] { describe(v, c.can); });
  v.section("imu_serial", "Xsens MT on a serial line (imu: xsens)", [&] { describe(v, c.imu_serial); });
  v.section("vlp16", "Velodyne VLP-16 over UDP (lidar: vlp16)", [&] { describe(v, c.vlp16); });
  v.section("tum", "TUM RGB-D file sequence (camera: tum)", [&] { describe(v, c.tum); });
  v.section("realsense", "RealSense D4xx over the UVC driver (camera: realsense)", [&] { describe(v, c.realsense); });
  v.section("gpio", "radiation probe pulses on GPIO (radiation: gpio)", [&] { describe(v, c.gpio); });
}

}  // namespace tslam::app
