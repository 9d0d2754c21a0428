// Cloud files: every reader's round trip, every malformed-file error, and
// non-finite points dropped and counted.
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>

#include "test_support.hpp"
#include "tslam/registration/cloud_io.hpp"

namespace reg = tslam::registration;
using Catch::Matchers::Contains;

namespace {

reg::PointCloud sampleCloud(bool all_attributes) {
  reg::PointCloud c;
  for (int i = 0; i < 50; ++i) {
    c.positions.emplace_back(0.25f * i, -1.5f + 0.01f * i, 3.0f - 0.125f * i);
    if (!all_attributes) continue;
    c.normals.push_back(Eigen::Vector3f(1.0f, 0.1f * i, -0.5f).normalized());
    c.intensities.push_back(static_cast<float>(i % 7) * 10.0f);
    c.rings.push_back(static_cast<std::uint16_t>(i % 32));
    c.times.push_back(1e-4f * i);
  }
  if (!all_attributes) c.intensities.assign(c.size(), 5.0f);
  return c;
}

void requireSame(const reg::PointCloud& a, const reg::PointCloud& b) {
  REQUIRE(a.size() == b.size());
  REQUIRE(a.normals.size() == b.normals.size());
  REQUIRE(a.intensities == b.intensities);
  REQUIRE(a.rings == b.rings);
  REQUIRE(a.times == b.times);
  for (std::size_t i = 0; i < a.size(); ++i) {
    REQUIRE(a.positions[i] == b.positions[i]);
    if (a.hasNormals()) REQUIRE(a.normals[i] == b.normals[i]);
  }
}

std::string errorOf(const std::filesystem::path& path) {
  try {
    reg::readCloud(path);
  } catch (const reg::CloudFileError& e) {
    return e.what();
  }
  FAIL("no error reading " << path);
  return {};
}

}  // namespace

TEST_CASE("every cloud format round-trips its attributes") {
  tslam::test::TempDir dir;
  const auto cloud = sampleCloud(true);
  for (auto [format, name] : {std::pair{reg::CloudFormat::PlyAscii, "a.ply"},
                              {reg::CloudFormat::PlyBinary, "b.ply"},
                              {reg::CloudFormat::PcdAscii, "a.pcd"},
                              {reg::CloudFormat::PcdBinary, "b.pcd"},
                              {reg::CloudFormat::PcdBinaryCompressed, "c.pcd"}}) {
    INFO(name);
    reg::writeCloud(dir / name, cloud, format);
    const auto file = reg::readCloud(dir / name);
    CHECK(file.points_in_file == cloud.size());
    CHECK(file.dropped_non_finite == 0);
    requireSame(file.cloud, cloud);
  }
}

TEST_CASE("KITTI .bin round-trips positions and intensity") {
  tslam::test::TempDir dir;
  const auto cloud = sampleCloud(false);
  reg::writeCloud(dir / "scan.bin", cloud, reg::CloudFormat::KittiBin);
  CHECK(std::filesystem::file_size(dir / "scan.bin") == cloud.size() * 16);
  requireSame(reg::readCloud(dir / "scan.bin").cloud, cloud);
}

TEST_CASE("NaN and inf points are dropped and counted") {
  tslam::test::TempDir dir;
  tslam::test::writeFile(dir / "nan.ply",
                         "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                         "property float z\nend_header\n1 2 3\nnan 0 0\n4 5 6\n0 inf 1\n");
  auto file = reg::readCloud(dir / "nan.ply");
  CHECK(file.points_in_file == 4);
  CHECK(file.dropped_non_finite == 2);
  REQUIRE(file.cloud.size() == 2);
  CHECK(file.cloud.positions[1] == Eigen::Vector3f(4, 5, 6));

  reg::PointCloud with_nan = sampleCloud(false);
  with_nan.positions[3].y() = std::numeric_limits<float>::quiet_NaN();
  reg::writeCloud(dir / "nan.bin", with_nan, reg::CloudFormat::KittiBin);
  file = reg::readCloud(dir / "nan.bin");
  CHECK(file.dropped_non_finite == 1);
  CHECK(file.cloud.size() == with_nan.size() - 1);
}

TEST_CASE("a truncated binary file is an error naming the file") {
  tslam::test::TempDir dir;
  const auto cloud = sampleCloud(true);
  for (auto [format, name] : {std::pair{reg::CloudFormat::PlyBinary, "t.ply"}, {reg::CloudFormat::PcdBinary, "t.pcd"},
                              {reg::CloudFormat::PcdBinaryCompressed, "tc.pcd"}}) {
    reg::writeCloud(dir / name, cloud, format);
    std::filesystem::resize_file(dir / name, std::filesystem::file_size(dir / name) - 7);
    const std::string what = errorOf(dir / name);
    CHECK_THAT(what, Contains(name) && Contains("truncated"));
  }
  reg::writeCloud(dir / "t.bin", cloud, reg::CloudFormat::KittiBin);
  std::filesystem::resize_file(dir / "t.bin", std::filesystem::file_size(dir / "t.bin") - 3);
  CHECK_THAT(errorOf(dir / "t.bin"), Contains("t.bin") && Contains("multiple of 16"));
}

TEST_CASE("malformed headers and bodies are errors saying what is wrong") {
  tslam::test::TempDir dir;
  const std::string ply_head = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n";
  const std::vector<std::pair<std::string, std::string>> cases{
      {ply_head + "property float z\nend_header\n1 2 3\n1 2 x\n", "line 9: 'x' is not a number"},
      {ply_head + "property float z\nend_header\n1 2 3\n", "2 vertices declared, 1 found"},
      {ply_head + "property float z\nend_header\n1 2 3\n4 5\n", "line 9: 2 values, expected 3"},
      {ply_head + "end_header\n1 2\n3 4\n", "no x, y and z fields"},
      {ply_head + "property float z\n", "no end_header"},
      {"ply\nformat binary_big_endian 1.0\nelement vertex 0\nend_header\n", "binary_big_endian' is not supported"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar int idx\nend_header\n", "list property"},
      {"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA lzf\n", "line 6: unknown DATA 'lzf'"},
      {"VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n", "different lengths"},
      {"VERSION 0.7\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n", "no FIELDS line"},
      {"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 2\nDATA ascii\n1 2 3\n",
       "2 points declared, 1 found"},
  };
  int n = 0;
  for (const auto& [content, expected] : cases) {
    const auto path = dir / ("bad" + std::to_string(n++) + (content[0] == 'p' ? ".ply" : ".pcd"));
    tslam::test::writeFile(path, content);
    INFO(content);
    CHECK_THAT(errorOf(path), Contains(path.filename().string()) && Contains(expected));
  }
  tslam::test::writeFile(dir / "notes.txt", "hello");
  CHECK_THAT(errorOf(dir / "notes.txt"), Contains("unknown cloud format"));
  CHECK_THAT(errorOf(dir / "missing.ply"), Contains("missing.ply") && Contains("cannot open"));
}

TEST_CASE("the real KITTI pair reads with its declared point counts") {
  const auto data = tslam::test::dataDir();
  if (!data) TSLAM_SKIP("shared data not found (TSLAM_DATA_DIR)");
  const auto file = reg::readCloud(*data / "scans/kitti_pair/source.ply");
  CHECK(file.points_in_file == 69792);
  CHECK(file.cloud.size() + file.dropped_non_finite == 69792);
  CHECK(file.cloud.hasIntensities());
}
