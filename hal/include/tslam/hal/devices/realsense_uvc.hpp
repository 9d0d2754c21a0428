#pragma once
// An Intel RealSense D4xx camera over the kernel's UVC driver, without
// librealsense2: the depth node streams Z16, the colour node YUYV or RGB24
// (two V4l2Captures), frames are paired by their driver timestamps
// (FramePairing), depth is registered to the colour camera
// (codec::uvc::alignDepthToColour) and delivered as RgbdFrames with the
// colour intrinsics. The intrinsics, the depth-to-colour extrinsics and the
// depth scale come from the configuration: the camera's own calibration
// table (read through the UVC extension unit) is not read. A node that goes
// away (unplugged) makes the camera disconnected; read() reopens both nodes
// every reconnect_interval until they are back.
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>

#include "tslam/hal/device.hpp"
#include "tslam/hal/devices/frame_pairing.hpp"
#include "tslam/hal/devices/v4l2_capture.hpp"

namespace tslam::hal::devices {

struct RealsenseUvcConfig {
  V4l2CaptureConfig depth{"/dev/video0", codec::uvc::PixelFormat::z16, 640, 480, 30, 4};
  V4l2CaptureConfig colour{"/dev/video4", codec::uvc::PixelFormat::yuyv, 640, 480, 30, 4};
  CameraIntrinsics depth_intrinsics;   // width/height are the depth stream's; depth_scale_m the Z16 unit
  CameraIntrinsics colour_intrinsics;  // of the delivered frames
  Eigen::Isometry3d T_colour_depth = Eigen::Isometry3d::Identity();
  Duration pair_tolerance = std::chrono::milliseconds(10);
  Duration stale_timeout = std::chrono::milliseconds(500);
  Duration reconnect_interval = std::chrono::milliseconds(1000);
};

struct RealsenseUvcStats {
  std::uint64_t depth_frames = 0;
  std::uint64_t colour_frames = 0;
  std::uint64_t frames = 0;          // RgbdFrames delivered
  std::uint64_t decode_errors = 0;   // truncated or flagged driver buffers
  std::uint64_t unpaired = 0;        // depth or colour frames without a partner
  std::uint64_t out_of_order = 0;    // paired frames not newer than the last one
  std::uint64_t lost = 0;            // gaps in the driver's frame sequence, both nodes
  std::uint64_t reconnects = 0;
};

class RealsenseUvcCamera final : public RgbdCamera {
 public:
  // Throws DeviceError for intrinsics that do not match the stream sizes.
  explicit RealsenseUvcCamera(RealsenseUvcConfig config);
  std::string name() const override { return "realsense:" + config_.depth.device + "+" + config_.colour.device; }
  void open() override;
  ReadResult<RgbdFrame> read(Duration timeout) override;
  Health health() const override;
  void close() override;
  RealsenseUvcStats stats() const;

 private:
  bool reopen(std::string& reason);
  std::optional<RgbdFrame> take(V4l2Capture& capture, std::string& disconnect_reason);
  std::optional<RgbdFrame> toFrame(DepthColourPair pair);
  void markDisconnected(std::string reason);

  RealsenseUvcConfig config_;
  V4l2Capture depth_, colour_;
  FramePairing pairing_;
  bool connected_ = false;
  std::string disconnect_reason_ = "not opened";
  std::string last_error_;
  Time opened_at_{};
  std::optional<Time> last_attempt_, last_arrival_, last_stamp_;
  RealsenseUvcStats stats_;
};

}  // namespace tslam::hal::devices
