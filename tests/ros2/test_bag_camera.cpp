// An RGB-D camera in a ROS 2 bag written by the official libraries: colour +
// registered depth Images with their CameraInfo (the realsense2_camera
// topics) paired by stamp into RgbdFrames, the camera's mounting from
// /tf_static, and a clear error where the intrinsics are missing.
#include <catch2/catch.hpp>

#include "bag_fixtures.hpp"
#include "test_support.hpp"
#include "tslam/hal/ros2/bag_source.hpp"

using namespace tslam::hal;
using namespace tslam::hal::ros2;
using namespace tslam::test::ros2;
using Catch::Contains;

namespace {

constexpr std::uint64_t kMs = 1'000'000;
constexpr int kWidth = 8, kHeight = 6;

std::uint8_t colourAt(int frame, int i) { return static_cast<std::uint8_t>(frame * 31 + i * 7); }
std::uint16_t depthAt(int frame, int i) { return static_cast<std::uint16_t>(500 + frame * 100 + i); }

nlohmann::json image(BagPlan& plan, std::uint64_t stamp_ns, const std::string& encoding, int frame) {
  const bool depth = encoding == "16UC1";
  std::vector<std::uint8_t> data;
  for (int i = 0; i < kWidth * kHeight; ++i) {
    if (depth) {
      const std::uint16_t d = depthAt(frame, i);
      data.push_back(static_cast<std::uint8_t>(d & 0xFF));
      data.push_back(static_cast<std::uint8_t>(d >> 8));
    } else {
      for (int c = 0; c < 3; ++c) data.push_back(colourAt(frame, 3 * i + c));
    }
  }
  const Time stamp = timeFromNanoseconds(static_cast<std::int64_t>(stamp_ns));
  return {{"header", header(stamp, depth ? "camera_depth_optical_frame" : "camera_color_optical_frame")},
          {"height", kHeight},
          {"width", kWidth},
          {"encoding", encoding},
          {"is_bigendian", 0},
          {"step", kWidth * (depth ? 2 : 3)},
          {"data", plan.blob(data)}};
}

nlohmann::json cameraInfo(std::uint64_t stamp_ns, double fx) {
  const Time stamp = timeFromNanoseconds(static_cast<std::int64_t>(stamp_ns));
  return {{"header", header(stamp, "camera_color_optical_frame")},
          {"height", kHeight},
          {"width", kWidth},
          {"distortion_model", "plumb_bob"},
          {"d", {0, 0, 0, 0, 0}},
          {"k", {fx, 0, 3.5, 0, fx + 1, 2.5, 0, 0, 1}},
          {"r", {1, 0, 0, 0, 1, 0, 0, 0, 1}},
          {"p", {fx, 0, 3.5, 0, 0, fx + 1, 2.5, 0, 0, 0, 1, 0}},
          {"binning_x", 0},
          {"binning_y", 0},
          {"roi", {{"x_offset", 0}, {"y_offset", 0}, {"height", 0}, {"width", 0}, {"do_rectify", false}}}};
}

Eigen::Isometry3d T_base_camera() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.35, 0.0, 0.55);
  T.linear() = (Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return T;
}

// 5 colour frames at 10 Hz, each depth image logged 5 ms after its colour
// image, the depth of frame 2 missing; the colour and the depth camera each
// with a CameraInfo (the colour one is the frames' intrinsics).
void writeCameraBag(const tslam::test::TempDir& dir, const std::filesystem::path& bag, bool with_info) {
  BagPlan plan(dir.path());
  plan.channel("/tf_static", "tf2_msgs/msg/TFMessage");
  plan.channel("/camera/color/image_raw", "sensor_msgs/msg/Image");
  plan.channel("/camera/aligned_depth_to_color/image_raw", "sensor_msgs/msg/Image");
  if (with_info) {
    plan.channel("/camera/color/camera_info", "sensor_msgs/msg/CameraInfo");
    plan.channel("/camera/depth/camera_info", "sensor_msgs/msg/CameraInfo");
  }
  plan.channel("/imu", "sensor_msgs/msg/Imu");
  plan.message("/tf_static", 0, tfStatic(Time{}, {{"camera_color_optical_frame", T_base_camera()}}));
  for (int f = 0; f < 5; ++f) {
    const std::uint64_t t = (1000 + 100 * static_cast<std::uint64_t>(f)) * kMs;
    if (with_info) {
      plan.message("/camera/color/camera_info", t, cameraInfo(t, 300.0));
      plan.message("/camera/depth/camera_info", t, cameraInfo(t, 999.0));
    }
    plan.message("/camera/color/image_raw", t, image(plan, t, "rgb8", f));
    if (f != 2) plan.message("/camera/aligned_depth_to_color/image_raw", t + 5 * kMs, image(plan, t, "16UC1", f));
    ImuSample imu;
    imu.stamp = timeFromNanoseconds(static_cast<std::int64_t>(t));
    imu.linear_acceleration_m_s2 = {0, 0, 9.81};
    plan.message("/imu", t, tslam::test::ros2::imu(imu, "base_link"));
  }
  plan.write(bag);
}

}  // namespace

TEST_CASE("a ROS 2 bag's colour + depth Images and CameraInfo become RGB-D frames, paired by stamp") {
  if (const auto why = whyNoNode()) TSLAM_SKIP(*why);
  tslam::test::TempDir dir;
  writeCameraBag(dir, dir / "camera.mcap", true);
  BagSource source(dir / "camera.mcap");
  const BagLayout& layout = source.layout();
  INFO(describeLayout(layout));
  CHECK(source.hasCamera());
  CHECK(layout.used.at(TopicKind::colour).topic == "/camera/color/image_raw");
  CHECK(layout.used.at(TopicKind::depth).topic == "/camera/aligned_depth_to_color/image_raw");
  CHECK(layout.used.at(TopicKind::camera_info).topic == "/camera/color/camera_info");
  REQUIRE(layout.T_base_sensor.count(TopicKind::colour));
  CHECK(layout.T_base_sensor.at(TopicKind::colour).isApprox(T_base_camera(), 1e-12));

  std::vector<RgbdFrame> frames;
  while (auto m = source.next())
    if (auto* frame = std::get_if<RgbdFrame>(&*m)) frames.push_back(std::move(*frame));
  REQUIRE(frames.size() == 4);  // frame 2 has no depth
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const int f = k < 2 ? static_cast<int>(k) : static_cast<int>(k) + 1;
    const RgbdFrame& frame = frames[k];
    CHECK(frame.stamp == timeFromNanoseconds(static_cast<std::int64_t>((1000 + 100 * f) * kMs)));
    CHECK(frame.intrinsics.width == kWidth);
    CHECK(frame.intrinsics.fx == 300.0);  // the colour camera's, not the depth camera's
    CHECK(frame.intrinsics.fy == 301.0);
    CHECK(frame.intrinsics.cx == 3.5);
    CHECK(frame.intrinsics.depth_scale_m == 0.001);
    REQUIRE(frame.valid());
    CHECK(frame.rgb[5] == colourAt(f, 5));
    CHECK(frame.depth[kWidth * kHeight - 1] == depthAt(f, kWidth * kHeight - 1));
  }
}

TEST_CASE("a ROS 2 bag with colour and depth but no CameraInfo is refused, naming the topics") {
  if (const auto why = whyNoNode()) TSLAM_SKIP(*why);
  tslam::test::TempDir dir;
  writeCameraBag(dir, dir / "camera.mcap", false);
  CHECK_THROWS_WITH(BagSource(dir / "camera.mcap"),
                    Contains("camera.mcap") && Contains("/camera/color/image_raw") && Contains("CameraInfo"));
}
