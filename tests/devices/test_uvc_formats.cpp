// The RealSense-over-UVC decoders, frame pairing and registration, from
// synthesised byte streams laid out as the uvcvideo driver delivers them
// (little-endian Z16, YUYV 4:2:2, RGB24, rows padded to bytesperline).
#include <catch2/catch.hpp>
#include <cstdint>
#include <vector>

#include "tslam/hal/codec/uvc_formats.hpp"
#include "tslam/hal/devices/frame_pairing.hpp"

namespace uvc = tslam::hal::codec::uvc;
using namespace tslam::hal;
using namespace tslam::hal::devices;

TEST_CASE("uvc: Z16 decodes little-endian depth and skips row padding", "[devices][uvc]") {
  // 3x2 depth, rows padded from 6 to 8 bytes; the padding is 0xEE.
  const std::vector<std::uint8_t> bytes{0x01, 0x00, 0x34, 0x12, 0xFF, 0xFF, 0xEE, 0xEE,
                                        0x00, 0x00, 0xE8, 0x03, 0x10, 0x27};
  const auto depth = uvc::decodeZ16(bytes, {3, 2, 8});
  REQUIRE(depth.ok());
  CHECK(depth.value() == std::vector<std::uint16_t>{1, 0x1234, 0xFFFF, 0, 1000, 10000});
}

TEST_CASE("uvc: truncated or inconsistent buffers are errors naming the format", "[devices][uvc]") {
  const std::vector<std::uint8_t> bytes(13, 0);
  const auto short_z16 = uvc::decodeZ16(bytes, {3, 2, 8});
  REQUIRE_FALSE(short_z16.ok());
  CHECK_THAT(short_z16.error(), Catch::Contains("Z16 : truncated buffer, 13 bytes") && Catch::Contains("needing 14"));
  const auto narrow = uvc::decodeYuyvToRgb8(bytes, {4, 1, 6});
  REQUIRE_FALSE(narrow.ok());
  CHECK_THAT(narrow.error(), Catch::Contains("bytes per line 6 < 8"));
  CHECK_FALSE(uvc::decodeYuyvToRgb8(bytes, {3, 1, 6}).ok());  // odd width
  CHECK_FALSE(uvc::decodeRgb24(bytes, {0, 1, 0}).ok());
  CHECK_FALSE(uvc::decodeColour(uvc::PixelFormat::z16, bytes, {2, 1, 4}).ok());
}

TEST_CASE("uvc: YUYV converts with BT.601 limited range, chroma shared by two pixels", "[devices][uvc]") {
  // Black, white, then (Y=81, U=90, V=240): pure red; (Y=145, U=54, V=34): green.
  const std::vector<std::uint8_t> bytes{16, 128, 235, 128, 81, 90, 81, 240, 0, 0,
                                        145, 54, 145, 34, 41, 240, 41, 110, 0, 0};
  const auto rgb = uvc::decodeYuyvToRgb8(bytes, {4, 2, 10});
  REQUIRE(rgb.ok());
  REQUIRE(rgb.value().size() == 4 * 2 * 3);
  const auto pixel = [&](int i) {
    const auto* p = rgb.value().data() + 3 * i;
    return std::vector<int>{p[0], p[1], p[2]};
  };
  CHECK(pixel(0) == std::vector<int>{0, 0, 0});
  CHECK(pixel(1) == std::vector<int>{255, 255, 255});
  const auto red = pixel(2);
  CHECK(red[0] >= 250);
  CHECK(red[1] <= 5);
  CHECK(red[2] <= 5);
  const auto green = pixel(4);
  CHECK(green[0] <= 5);
  CHECK(green[1] >= 250);
  CHECK(green[2] <= 5);
  const auto blue = pixel(6);  // Y=41, U=240, V=110
  CHECK(blue[2] >= 250);
  CHECK(blue[0] <= 5);
}

TEST_CASE("uvc: RGB24 drops the row padding", "[devices][uvc]") {
  const std::vector<std::uint8_t> bytes{1, 2, 3, 4, 5, 6, 9, 9, 7, 8, 9, 10, 11, 12};
  const auto rgb = uvc::decodeRgb24(bytes, {2, 2, 8});
  REQUIRE(rgb.ok());
  CHECK(rgb.value() == std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12});
  CHECK(uvc::fourccText(uvc::fourcc(uvc::PixelFormat::rgb24)) == "RGB3");
  CHECK(uvc::fourccText(uvc::fourcc(uvc::PixelFormat::yuyv)) == "YUYV");
}

namespace {
Time ms(int t) { return timeFromNanoseconds(std::int64_t{t} * 1'000'000); }
DepthImage depthAt(int t) { return {ms(t), {static_cast<std::uint16_t>(t)}}; }
ColourImage colourAt(int t) { return {ms(t), {static_cast<std::uint8_t>(t)}}; }
}  // namespace

TEST_CASE("uvc: frames pair with the nearest partner within the tolerance", "[devices][uvc]") {
  FramePairing pairing(std::chrono::milliseconds(10));
  CHECK_FALSE(pairing.addDepth(depthAt(0)));
  auto pair = pairing.addColour(colourAt(3));
  REQUIRE(pair);
  CHECK(pair->depth.stamp == ms(0));
  CHECK(pair->colour.stamp == ms(3));
  // Colour runs ahead by two frames; depth catches up and takes the nearest.
  CHECK_FALSE(pairing.addColour(colourAt(33)));
  CHECK_FALSE(pairing.addColour(colourAt(66)));
  pair = pairing.addDepth(depthAt(64));
  REQUIRE(pair);
  CHECK(pair->colour.stamp == ms(66));
  CHECK(pairing.unpaired() == 1);  // colour 33: depth moved past it
  // A depth frame with no colour near it waits, then is dropped.
  CHECK_FALSE(pairing.addDepth(depthAt(100)));
  CHECK_FALSE(pairing.addColour(colourAt(120)));  // 20 ms away: depth 100 can pair with nothing now
  CHECK(pairing.unpaired() == 2);
  CHECK_FALSE(pairing.addDepth(depthAt(140)));  // and colour 120 with nothing either
  CHECK(pairing.unpaired() == 3);
}

TEST_CASE("uvc: one stream alone never pairs and its backlog is bounded", "[devices][uvc]") {
  FramePairing pairing(std::chrono::milliseconds(5), 4);
  for (int i = 0; i < 10; ++i) CHECK_FALSE(pairing.addDepth(depthAt(33 * i)));
  CHECK(pairing.unpaired() == 6);
  pairing.clear();
  CHECK_FALSE(pairing.addColour(colourAt(300)));
  CHECK(pairing.unpaired() == 6);
}

TEST_CASE("uvc: depth registered to colour moves with the extrinsics", "[devices][uvc]") {
  CameraIntrinsics k{4, 4, 2.0, 2.0, 1.5, 1.5, 0.001};
  std::vector<std::uint16_t> depth(16, 0);
  depth[1 * 4 + 1] = 2000;  // 2 m at pixel (1,1)
  const auto same = uvc::alignDepthToColour(depth, k, k, Eigen::Isometry3d::Identity());
  REQUIRE(same.ok());
  CHECK(same.value() == depth);
  // The depth camera 1 m to the colour camera's +x: a point 2 m ahead moves
  // fx * 1 / 2 = 1 pixel right.
  Eigen::Isometry3d T_colour_depth = Eigen::Isometry3d::Identity();
  T_colour_depth.translation().x() = 1.0;
  const auto shifted = uvc::alignDepthToColour(depth, k, k, T_colour_depth);
  REQUIRE(shifted.ok());
  CHECK(shifted.value()[1 * 4 + 2] == 2000);
  CHECK(shifted.value()[1 * 4 + 1] == 0);
  // Colour depth units differ: 2 m in 0.1 mm units.
  CameraIntrinsics fine = k;
  fine.depth_scale_m = 0.0001;
  CHECK(uvc::alignDepthToColour(depth, k, fine, Eigen::Isometry3d::Identity()).value()[5] == 20000);
  CHECK_FALSE(uvc::alignDepthToColour(std::vector<std::uint16_t>(15, 0), k, k, Eigen::Isometry3d::Identity()).ok());
}
