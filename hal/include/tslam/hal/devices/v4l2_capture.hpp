#pragma once
// One V4L2 video capture node (/dev/videoN, e.g. a UVC camera's depth or
// colour stream): QUERYCAP, S_FMT, S_PARM, REQBUFS with mmap'ed buffers,
// then QBUF/DQBUF with poll and a timeout. Frames are copied out of the
// driver's buffer and stamped with the driver's buffer timestamp when it is
// CLOCK_MONOTONIC (the uvcvideo driver's: the same clock as SensorClock),
// else with the arrival time. open() throws DeviceError naming the device
// and the ioctl that failed; a node that goes away while streaming (ENODEV,
// POLLERR) makes read() return disconnected, and open() may be called again.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "tslam/hal/codec/uvc_formats.hpp"
#include "tslam/hal/device.hpp"
#include "tslam/hal/devices/unique_fd.hpp"

struct timeval;

namespace tslam::hal::devices {

struct V4l2CaptureConfig {
  std::string device = "/dev/video0";
  codec::uvc::PixelFormat format = codec::uvc::PixelFormat::z16;
  int width = 640;
  int height = 480;
  int fps = 30;      // requested with S_PARM; 0 leaves the driver's rate
  int buffers = 4;   // driver buffers (the kernel may grant more or fewer)
};

struct V4l2Frame {
  Time stamp{};
  std::uint32_t sequence = 0;        // the driver's frame counter
  bool driver_stamp = false;         // stamp is the driver's, not the arrival time
  codec::uvc::ImageLayout layout;    // as negotiated
  std::vector<std::uint8_t> bytes;   // bytesused of the buffer
};

// The frame time: the driver's timestamp if `flags` say it is monotonic,
// else `arrival`.
Time v4l2FrameTime(const timeval& driver_stamp, std::uint32_t flags, Time arrival, bool& driver_stamp_used) noexcept;

class V4l2Capture {
 public:
  explicit V4l2Capture(V4l2CaptureConfig config) : config_(std::move(config)) {}
  ~V4l2Capture() { close(); }
  V4l2Capture(const V4l2Capture&) = delete;
  V4l2Capture& operator=(const V4l2Capture&) = delete;

  const std::string& device() const noexcept { return config_.device; }
  void open();
  // A frame, timeout, or disconnected (with the reason).
  ReadResult<V4l2Frame> read(Duration timeout);
  void close() noexcept;
  bool isOpen() const noexcept { return fd_.valid(); }
  // The node's descriptor, to poll several nodes at once (-1 when closed).
  int fd() const noexcept { return fd_.get(); }
  // The layout the driver granted (valid after open()).
  const codec::uvc::ImageLayout& layout() const noexcept { return layout_; }
  // The QUERYCAP driver and card names ("uvcvideo", "Intel(R) RealSense(TM) Depth Ca").
  const std::string& driver() const noexcept { return driver_; }
  const std::string& card() const noexcept { return card_; }
  std::uint64_t frames() const noexcept { return frames_; }
  std::uint64_t lostFrames() const noexcept { return lost_; }  // gaps in the driver's sequence

 private:
  struct Buffer {
    void* start = nullptr;
    std::size_t length = 0;
  };
  [[noreturn]] void fail(const char* ioctl_name, int error);
  void queryCapabilities();
  void setFormat();
  void setFrameRate();
  void mapBuffers();
  ReadResult<V4l2Frame> dequeue();
  ReadResult<V4l2Frame> disconnected(const std::string& what, int error);

  V4l2CaptureConfig config_;
  UniqueFd fd_;
  std::vector<Buffer> buffers_;
  bool streaming_ = false;
  codec::uvc::ImageLayout layout_;
  std::string driver_, card_;
  std::optional<std::uint32_t> last_sequence_;
  std::uint64_t frames_ = 0;
  std::uint64_t lost_ = 0;
};

}  // namespace tslam::hal::devices
