#include "tslam/hal/devices/v4l2_capture.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/time.h>

#include <cerrno>
#include <cstring>

namespace tslam::hal::devices {

namespace {

int xioctl(int fd, unsigned long request, void* arg) noexcept {
  int r = 0;
  do r = ::ioctl(fd, request, arg);
  while (r < 0 && errno == EINTR);
  return r;
}

std::string fixedString(const std::uint8_t* text, std::size_t size) {
  return {reinterpret_cast<const char*>(text), strnlen(reinterpret_cast<const char*>(text), size)};
}

}  // namespace

Time v4l2FrameTime(const timeval& driver_stamp, std::uint32_t flags, Time arrival, bool& driver_stamp_used) noexcept {
  const bool monotonic = (flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
  driver_stamp_used = monotonic && (driver_stamp.tv_sec != 0 || driver_stamp.tv_usec != 0);
  if (!driver_stamp_used) return arrival;
  return timeFromNanoseconds(static_cast<std::int64_t>(driver_stamp.tv_sec) * 1'000'000'000LL +
                             static_cast<std::int64_t>(driver_stamp.tv_usec) * 1000LL);
}

void V4l2Capture::fail(const char* ioctl_name, int error) {
  const std::string message = "v4l2 " + config_.device + ": " + ioctl_name + ": " + errnoText(error);
  close();
  throw DeviceError(message);
}

void V4l2Capture::open() {
  close();
  fd_ = UniqueFd(::open(config_.device.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC));
  if (!fd_.valid()) fail("open", errno);
  queryCapabilities();
  setFormat();
  setFrameRate();
  mapBuffers();
  for (std::size_t i = 0; i < buffers_.size(); ++i) {
    v4l2_buffer buffer{};
    buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buffer.memory = V4L2_MEMORY_MMAP;
    buffer.index = static_cast<std::uint32_t>(i);
    if (xioctl(fd_.get(), VIDIOC_QBUF, &buffer) < 0) fail("VIDIOC_QBUF", errno);
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(fd_.get(), VIDIOC_STREAMON, &type) < 0) fail("VIDIOC_STREAMON", errno);
  streaming_ = true;
  last_sequence_.reset();
}

void V4l2Capture::queryCapabilities() {
  v4l2_capability caps{};
  if (xioctl(fd_.get(), VIDIOC_QUERYCAP, &caps) < 0) fail("VIDIOC_QUERYCAP", errno);
  driver_ = fixedString(caps.driver, sizeof caps.driver);
  card_ = fixedString(caps.card, sizeof caps.card);
  const std::uint32_t device_caps = (caps.capabilities & V4L2_CAP_DEVICE_CAPS) ? caps.device_caps : caps.capabilities;
  if (!(device_caps & V4L2_CAP_VIDEO_CAPTURE))
    throw DeviceError("v4l2 " + config_.device + ": VIDIOC_QUERYCAP: " + driver_ + " '" + card_ +
                      "' is not a video capture node (a UVC camera's metadata node?)");
  if (!(device_caps & V4L2_CAP_STREAMING))
    throw DeviceError("v4l2 " + config_.device + ": VIDIOC_QUERYCAP: no streaming (mmap) I/O");
}

void V4l2Capture::setFormat() {
  v4l2_format format{};
  format.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  format.fmt.pix.width = static_cast<std::uint32_t>(config_.width);
  format.fmt.pix.height = static_cast<std::uint32_t>(config_.height);
  format.fmt.pix.pixelformat = codec::uvc::fourcc(config_.format);
  format.fmt.pix.field = V4L2_FIELD_NONE;
  if (xioctl(fd_.get(), VIDIOC_S_FMT, &format) < 0) fail("VIDIOC_S_FMT", errno);
  // The driver answers with the nearest it has: anything else is an error,
  // not a silently different image.
  const auto& got = format.fmt.pix;
  if (got.pixelformat != codec::uvc::fourcc(config_.format) || got.width != static_cast<std::uint32_t>(config_.width) ||
      got.height != static_cast<std::uint32_t>(config_.height)) {
    const std::string message = "v4l2 " + config_.device + ": VIDIOC_S_FMT: asked " +
                                codec::uvc::fourccText(codec::uvc::fourcc(config_.format)) + " " +
                                std::to_string(config_.width) + "x" + std::to_string(config_.height) + ", driver gave " +
                                codec::uvc::fourccText(got.pixelformat) + " " + std::to_string(got.width) + "x" +
                                std::to_string(got.height);
    close();
    throw DeviceError(message);
  }
  layout_ = {static_cast<int>(got.width), static_cast<int>(got.height), got.bytesperline};
  if (layout_.bytes_per_line == 0)  // drivers may leave it 0 for packed formats
    layout_.bytes_per_line = static_cast<std::size_t>(got.width) * codec::uvc::bytesPerPixel(config_.format);
}

void V4l2Capture::setFrameRate() {
  if (config_.fps <= 0) return;
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  parm.parm.capture.timeperframe.numerator = 1;
  parm.parm.capture.timeperframe.denominator = static_cast<std::uint32_t>(config_.fps);
  // A node without frame-rate control streams at its fixed rate.
  if (xioctl(fd_.get(), VIDIOC_S_PARM, &parm) < 0 && errno != ENOTTY) fail("VIDIOC_S_PARM", errno);
}

void V4l2Capture::mapBuffers() {
  v4l2_requestbuffers request{};
  request.count = static_cast<std::uint32_t>(config_.buffers);
  request.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  request.memory = V4L2_MEMORY_MMAP;
  if (xioctl(fd_.get(), VIDIOC_REQBUFS, &request) < 0) fail("VIDIOC_REQBUFS", errno);
  if (request.count == 0) fail("VIDIOC_REQBUFS", ENOMEM);
  for (std::uint32_t i = 0; i < request.count; ++i) {
    v4l2_buffer buffer{};
    buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buffer.memory = V4L2_MEMORY_MMAP;
    buffer.index = i;
    if (xioctl(fd_.get(), VIDIOC_QUERYBUF, &buffer) < 0) fail("VIDIOC_QUERYBUF", errno);
    void* start = ::mmap(nullptr, buffer.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_.get(), buffer.m.offset);
    if (start == MAP_FAILED) fail("mmap", errno);
    buffers_.push_back({start, buffer.length});
  }
}

void V4l2Capture::close() noexcept {
  if (fd_.valid() && streaming_) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    xioctl(fd_.get(), VIDIOC_STREAMOFF, &type);  // fails harmlessly on a vanished node
  }
  streaming_ = false;
  for (const Buffer& b : buffers_) ::munmap(b.start, b.length);
  buffers_.clear();
  fd_.reset();
}

ReadResult<V4l2Frame> V4l2Capture::disconnected(const std::string& what, int error) {
  const std::string reason = "v4l2 " + config_.device + ": " + what + (error ? ": " + errnoText(error) : "");
  close();
  return {ReadStatus::disconnected, std::nullopt, reason};
}

ReadResult<V4l2Frame> V4l2Capture::read(Duration timeout) {
  if (!fd_.valid()) return {ReadStatus::disconnected, std::nullopt, "v4l2 " + config_.device + ": not open"};
  switch (waitReadable(fd_.get(), timeout)) {
    case WaitResult::timeout: return {ReadStatus::timeout, std::nullopt, "v4l2 " + config_.device + ": no frame"};
    case WaitResult::hangup:
    case WaitResult::error: return disconnected("poll: device gone", 0);
    case WaitResult::readable: break;
  }
  return dequeue();
}

ReadResult<V4l2Frame> V4l2Capture::dequeue() {
  v4l2_buffer buffer{};
  buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  buffer.memory = V4L2_MEMORY_MMAP;
  if (xioctl(fd_.get(), VIDIOC_DQBUF, &buffer) < 0) {
    if (errno == EAGAIN) return {ReadStatus::timeout, std::nullopt, "v4l2 " + config_.device + ": no frame"};
    return disconnected("VIDIOC_DQBUF", errno);
  }
  const Time arrival = SensorClock::now();
  V4l2Frame frame;
  frame.stamp = v4l2FrameTime(buffer.timestamp, buffer.flags, arrival, frame.driver_stamp);
  frame.sequence = buffer.sequence;
  frame.layout = layout_;
  if (buffer.index < buffers_.size()) {
    const auto* start = static_cast<const std::uint8_t*>(buffers_[buffer.index].start);
    const std::size_t used = std::min<std::size_t>(buffer.bytesused, buffers_[buffer.index].length);
    frame.bytes.assign(start, start + used);
  }
  // A corrupt frame (V4L2_BUF_FLAG_ERROR) is delivered short or flagged: the
  // decoder rejects a short one; a flagged one is dropped by emptying it.
  if (buffer.flags & V4L2_BUF_FLAG_ERROR) frame.bytes.clear();
  if (xioctl(fd_.get(), VIDIOC_QBUF, &buffer) < 0) return disconnected("VIDIOC_QBUF", errno);
  if (last_sequence_ && buffer.sequence > *last_sequence_ + 1) lost_ += buffer.sequence - *last_sequence_ - 1;
  last_sequence_ = buffer.sequence;
  ++frames_;
  return {ReadStatus::message, std::move(frame), ""};
}

}  // namespace tslam::hal::devices
