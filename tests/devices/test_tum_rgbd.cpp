// The TUM RGB-D file-sequence camera on a small sequence written here.
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>

#include "test_support.hpp"
#include "tslam/hal/devices/tum_rgbd.hpp"

using namespace tslam::hal;
using namespace tslam::hal::devices;
using Catch::Matchers::Contains;
using std::chrono::milliseconds;

namespace {

constexpr int kW = 32, kH = 24;

void writeImages(const tslam::test::TempDir& dir, int index, std::uint16_t depth_units) {
  cv::Mat bgr(kH, kW, CV_8UC3, cv::Scalar(10, 20 + index, 200));  // B, G, R
  cv::Mat depth(kH, kW, CV_16UC1, cv::Scalar(depth_units));
  depth.at<std::uint16_t>(0, 0) = 0;  // no return
  REQUIRE(cv::imwrite((dir / ("rgb/" + std::to_string(index) + ".png")).string(), bgr));
  REQUIRE(cv::imwrite((dir / ("depth/" + std::to_string(index) + ".png")).string(), depth));
}

void writeSequence(const tslam::test::TempDir& dir) {
  std::filesystem::create_directories(dir / "rgb");
  std::filesystem::create_directories(dir / "depth");
  for (int i = 0; i < 4; ++i) writeImages(dir, i, static_cast<std::uint16_t>(5000 + 1000 * i));
  // Colour 3 has no depth image close enough (0.05 s away): skipped.
  tslam::test::writeFile(dir / "rgb.txt",
                         "# color images\n# file: 'test'\n# timestamp filename\n"
                         "1305031102.175304 rgb/0.png\n1305031102.211214 rgb/1.png\n"
                         "1305031102.243211 rgb/2.png\n1305031102.275326 rgb/3.png\n");
  tslam::test::writeFile(dir / "depth.txt",
                         "# depth maps\n1305031102.160407 depth/0.png\n1305031102.226738 depth/1.png\n"
                         "1305031102.262886 depth/2.png\n1305031102.325 depth/3.png\n");
}

}  // namespace

TEST_CASE("TUM RGB-D sequence: pairing, colour order, 16-bit depth at 1/5000 m, end of stream") {
  tslam::test::TempDir dir;
  writeSequence(dir);
  TumRgbdConfig config;
  config.folder = dir.path();
  TumRgbdSequence camera(config);
  camera.open();
  CHECK(camera.frameCount() == 3);
  std::vector<RgbdFrame> frames;
  for (;;) {
    auto r = camera.read(milliseconds(10));
    if (r.status != ReadStatus::message) {
      CHECK(r.status == ReadStatus::end_of_stream);
      break;
    }
    frames.push_back(*r.message);
  }
  REQUIRE(frames.size() == 3);
  CHECK(toNanoseconds(frames[1].stamp) == 1305031102211214000LL);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const RgbdFrame& f = frames[i];
    REQUIRE(f.valid());
    CHECK(f.intrinsics.width == kW);
    CHECK(f.intrinsics.fx == 517.3);
    CHECK(f.intrinsics.depth_scale_m == Approx(0.0002));
    CHECK(f.rgb[0] == 200);  // R first
    CHECK(f.rgb[1] == 20 + i);
    CHECK(f.rgb[2] == 10);
    CHECK(f.depth[0] == 0);
    CHECK(f.depth[1] * f.intrinsics.depth_scale_m == Approx(1.0 + 0.2 * static_cast<double>(i)));
  }
  CHECK(camera.health().messages == 3);
}

TEST_CASE("TUM RGB-D sequence: bad lists and images are named") {
  tslam::test::TempDir dir;
  TumRgbdConfig config;
  config.folder = dir.path();
  CHECK_THROWS_WITH(TumRgbdSequence(config).open(), Contains("cannot open") && Contains("rgb.txt"));
  writeSequence(dir);
  tslam::test::writeFile(dir / "depth.txt", "# depth\n1305031102.160407 depth/0.png\n13050311x depth/1.png\n");
  CHECK_THROWS_WITH(TumRgbdSequence(config).open(),
                    Contains("depth.txt:3") && Contains("expected '<timestamp> <file>'"));

  // An 8-bit depth image and a missing colour file: skipped, counted, named.
  writeSequence(dir);
  cv::imwrite((dir / "depth/1.png").string(), cv::Mat(kH, kW, CV_8UC1, cv::Scalar(9)));
  std::filesystem::remove(dir / "rgb/2.png");
  TumRgbdSequence camera(config);
  camera.open();
  std::size_t delivered = 0;
  while (camera.read(milliseconds(10)).status == ReadStatus::message) ++delivered;
  CHECK(delivered == 1);
  CHECK(camera.health().garbage == 2);
  CHECK_THAT(camera.health().reason, Contains("rgb/2.png") && Contains("not a readable image"));
}
