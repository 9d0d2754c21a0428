// The V4L2 capture and the RealSense backend against the kernel's real
// interfaces: their errors on nodes that are not capture devices, and a real
// capture node when this machine has one (else skipped visibly).
#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <sys/time.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <optional>

#include "test_support.hpp"
#include "tslam/hal/devices/realsense_uvc.hpp"
#include "tslam/hal/devices/v4l2_capture.hpp"

using namespace tslam::hal;
using namespace tslam::hal::devices;
namespace uvc = tslam::hal::codec::uvc;

TEST_CASE("v4l2: a missing node and a non-video node name the device and the failing call", "[devices][v4l2]") {
  V4l2Capture missing({"/dev/tslam-no-such-video", uvc::PixelFormat::z16, 640, 480, 30, 4});
  CHECK_THROWS_WITH(missing.open(), Catch::Contains("v4l2 /dev/tslam-no-such-video: open: No such file"));
  CHECK_FALSE(missing.isOpen());
  V4l2Capture null_device({"/dev/null", uvc::PixelFormat::yuyv, 640, 480, 30, 4});
  // ENOTTY natively; the errno text is left open for emulators that map unknown ioctls differently.
  CHECK_THROWS_WITH(null_device.open(), Catch::Contains("v4l2 /dev/null: VIDIOC_QUERYCAP: "));
  CHECK_FALSE(null_device.isOpen());
  const ReadResult<V4l2Frame> read = null_device.read(std::chrono::milliseconds(1));
  CHECK(read.status == ReadStatus::disconnected);
  CHECK_THAT(read.reason, Catch::Contains("not open"));
}

TEST_CASE("v4l2: the driver's monotonic buffer time is the frame time, other clocks fall back", "[devices][v4l2]") {
  timeval driver{};
  driver.tv_sec = 1234;
  driver.tv_usec = 567890;
  const Time arrival = timeFromSeconds(2000.0);
  bool used = false;
  CHECK(toNanoseconds(v4l2FrameTime(driver, V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC, arrival, used)) == 1234567890000LL);
  CHECK(used);
  CHECK(v4l2FrameTime(driver, V4L2_BUF_FLAG_TIMESTAMP_COPY, arrival, used) == arrival);
  CHECK_FALSE(used);
  CHECK(v4l2FrameTime(timeval{}, V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC, arrival, used) == arrival);
  CHECK_FALSE(used);
}

namespace {
RealsenseUvcConfig cameraConfig(const std::string& depth_node, const std::string& colour_node) {
  RealsenseUvcConfig c;
  c.depth.device = depth_node;
  c.colour.device = colour_node;
  c.depth_intrinsics = {640, 480, 385.0, 385.0, 320.0, 240.0, 0.001};
  c.colour_intrinsics = {640, 480, 615.0, 615.0, 320.0, 240.0, 0.001};
  c.reconnect_interval = std::chrono::milliseconds(20);
  return c;
}
}  // namespace

TEST_CASE("realsense: settings that cannot describe the streams are refused", "[devices][v4l2]") {
  RealsenseUvcConfig c = cameraConfig("/dev/null", "/dev/null");
  c.colour_intrinsics.fx = 0;
  CHECK_THROWS_WITH(RealsenseUvcCamera(c), Catch::Contains("colour intrinsics have no focal length"));
  c = cameraConfig("/dev/null", "/dev/null");
  c.depth_intrinsics.width = 848;
  CHECK_THROWS_WITH(RealsenseUvcCamera(c), Catch::Contains("depth intrinsics 848x480 for a 640x480 stream"));
  c = cameraConfig("/dev/null", "/dev/null");
  c.colour.format = uvc::PixelFormat::z16;
  CHECK_THROWS_WITH(RealsenseUvcCamera(c), Catch::Contains("YUYV or RGB24"));
}

TEST_CASE("realsense: a camera that is not there is disconnected, and read retries the open", "[devices][v4l2]") {
  RealsenseUvcCamera camera(cameraConfig("/dev/tslam-no-depth", "/dev/null"));
  CHECK_THROWS_WITH(camera.open(), Catch::Contains("/dev/tslam-no-depth: open"));
  CHECK(camera.health().state == HealthState::disconnected);
  ReadResult<RgbdFrame> first = camera.read(std::chrono::milliseconds(1));
  CHECK(first.status == ReadStatus::disconnected);
  CHECK_THAT(first.reason, Catch::Contains("/dev/tslam-no-depth: open: No such file"));
  RealsenseUvcCamera wrong_colour(cameraConfig("/dev/null", "/dev/null"));
  const ReadResult<RgbdFrame> second = wrong_colour.read(std::chrono::milliseconds(1));
  CHECK(second.status == ReadStatus::disconnected);
  CHECK_THAT(second.reason, Catch::Contains("VIDIOC_QUERYCAP"));
  CHECK(wrong_colour.stats().reconnects == 0);
  CHECK_THAT(wrong_colour.health().reason, Catch::Contains("VIDIOC_QUERYCAP"));
}

namespace {
// The first /dev/video* node that is a capture device, with its current format.
std::optional<std::pair<std::string, v4l2_pix_format>> findCaptureNode();
}  // namespace

TEST_CASE("v4l2: a real capture node streams frames stamped on the monotonic clock", "[devices][v4l2]") {
  const auto node = findCaptureNode();
  if (!node) {
    tslam::test::skip("no V4L2 capture node (/dev/video*) on this machine and no vivid module to load");
    return;
  }
  const v4l2_pix_format& pix = node->second;
  std::optional<uvc::PixelFormat> format;
  for (auto f : {uvc::PixelFormat::yuyv, uvc::PixelFormat::rgb24, uvc::PixelFormat::z16})
    if (uvc::fourcc(f) == pix.pixelformat) format = f;
  if (!format) {
    tslam::test::skip(node->first + " streams " + uvc::fourccText(pix.pixelformat) + ", not Z16/YUYV/RGB24");
    return;
  }
  V4l2Capture capture({node->first, *format, static_cast<int>(pix.width), static_cast<int>(pix.height), 0, 4});
  capture.open();
  const Time before = SensorClock::now();
  const ReadResult<V4l2Frame> got = capture.read(std::chrono::seconds(2));
  REQUIRE(got.status == ReadStatus::message);
  CHECK(got.message->bytes.size() >= capture.layout().bytes_per_line * (pix.height - 1));
  if (got.message->driver_stamp) {
    CHECK(got.message->stamp <= SensorClock::now());
    CHECK(got.message->stamp > before - std::chrono::seconds(1));
  }
  const auto decoded = *format == uvc::PixelFormat::z16 ? uvc::decodeZ16(got.message->bytes, capture.layout()).ok()
                                                        : uvc::decodeColour(*format, got.message->bytes, capture.layout()).ok();
  CHECK(decoded);
}

namespace {
std::optional<std::pair<std::string, v4l2_pix_format>> findCaptureNode() {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/dev", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("video", 0) != 0) continue;
    tslam::hal::devices::UniqueFd fd(::open(entry.path().c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC));
    if (!fd.valid()) continue;
    v4l2_capability caps{};
    if (::ioctl(fd.get(), VIDIOC_QUERYCAP, &caps) < 0) continue;
    const std::uint32_t dc = (caps.capabilities & V4L2_CAP_DEVICE_CAPS) ? caps.device_caps : caps.capabilities;
    if (!(dc & V4L2_CAP_VIDEO_CAPTURE) || !(dc & V4L2_CAP_STREAMING)) continue;
    v4l2_format format{};
    format.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (::ioctl(fd.get(), VIDIOC_G_FMT, &format) < 0) continue;
    return std::make_pair(entry.path().string(), format.fmt.pix);
  }
  return std::nullopt;
}
}  // namespace
