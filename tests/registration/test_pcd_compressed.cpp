// PCD `DATA binary_compressed` (PCL's LZF form): the LZF codec, our round
// trip, files written by PCL itself and ours read back by PCL (where PCL, a
// benchmark peer, is installed), and hostile files.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <tuple>

#include "lzf.hpp"
#include "test_support.hpp"
#include "tslam/registration/cloud_io.hpp"

namespace reg = tslam::registration;
namespace fs = std::filesystem;
using Catch::Matchers::Contains;

namespace {

// A scan-like cloud: structured enough that LZF finds copies, with every
// attribute our writer stores.
reg::PointCloud scanCloud(std::size_t n) {
  reg::PointCloud c;
  for (std::size_t i = 0; i < n; ++i) {
    const float a = 0.01f * static_cast<float>(i);
    c.positions.emplace_back(0.05f * static_cast<float>(i % 100), 2.0f * std::sin(a), -1.0f + 0.25f * (i / 100));
    c.normals.push_back(Eigen::Vector3f(std::cos(a), 0.5f, std::sin(a)).normalized());
    c.intensities.push_back(static_cast<float>(i % 7) * 10.0f);
    c.rings.push_back(static_cast<std::uint16_t>(i % 16));
    c.times.push_back(1e-5f * static_cast<float>(i));
  }
  return c;
}

reg::PointCloud positionsOnly(reg::PointCloud c) {
  c.normals.clear();
  c.intensities.clear();
  c.rings.clear();
  c.times.clear();
  return c;
}

struct Kept {
  bool normals = false, intensities = false, rings = false, times = false;
};

// `read` holds `expected`'s points but those with a non-finite coordinate,
// with the attributes `kept` bit for bit.
void requireSamePoints(const reg::CloudFile& read, const reg::PointCloud& expected, Kept kept) {
  std::size_t j = 0, dropped = 0;
  const reg::PointCloud& c = read.cloud;
  CHECK(c.hasNormals() == kept.normals);
  CHECK(c.hasIntensities() == kept.intensities);
  CHECK(c.hasRings() == kept.rings);
  CHECK(c.hasTimes() == kept.times);
  for (std::size_t i = 0; i < expected.size(); ++i) {
    if (!expected.positions[i].allFinite()) {
      ++dropped;
      continue;
    }
    REQUIRE(j < c.size());
    INFO("point " << i);
    REQUIRE(c.positions[j] == expected.positions[i]);
    if (kept.normals) REQUIRE(c.normals[j] == expected.normals[i]);
    if (kept.intensities) REQUIRE(c.intensities[j] == expected.intensities[i]);
    if (kept.rings) REQUIRE(c.rings[j] == expected.rings[i]);
    if (kept.times) REQUIRE(c.times[j] == expected.times[i]);
    ++j;
  }
  CHECK(j == c.size());
  CHECK(read.points_in_file == expected.size());
  CHECK(read.dropped_non_finite == dropped);
}

std::string errorOf(const fs::path& path) {
  try {
    reg::readCloud(path);
  } catch (const reg::CloudFileError& e) {
    return e.what();
  }
  return "(no error)";
}

std::string lzfErrorOf(const std::string& data, std::size_t size) {
  try {
    reg::detail::lzfDecompress(data, size);
  } catch (const reg::detail::LzfError& e) {
    return e.what();
  }
  return "(no error)";
}

std::string u32(std::uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), sizeof v); }

std::string compressedPcd(std::size_t points, std::uint32_t compressed, std::uint32_t uncompressed,
                          const std::string& lzf, const std::string& width = "") {
  const std::string w = width.empty() ? std::to_string(points) : width;
  return "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " + w + "\nHEIGHT 1\nPOINTS " +
         std::to_string(points) + "\nDATA binary_compressed\n" + u32(compressed) + u32(uncompressed) + lzf;
}

}  // namespace

TEST_CASE("LZF round-trips literals, overlapping runs, long copies and the window's far edge") {
  std::mt19937 rng(7);
  std::string noise(20000, '\0');
  for (char& b : noise) b = static_cast<char>(rng());
  std::string far_repeat = noise.substr(0, 8192) + noise.substr(0, 300);  // a copy from exactly 8192 back
  std::string structured;
  for (int i = 0; i < 5000; ++i) structured += std::to_string(i % 97) + ",";
  const std::vector<std::pair<const char*, std::string>> inputs{
      {"empty", ""},          {"one byte", "a"},          {"run", std::string(10000, 'z')},
      {"noise", noise},       {"far repeat", far_repeat}, {"structured", structured},
      {"two bytes", "ab"},    {"short repeat", "abcabcabcabc"}};
  for (const auto& [name, input] : inputs) {
    INFO(name);
    const std::string packed = reg::detail::lzfCompress(input);
    CHECK(reg::detail::lzfDecompress(packed, input.size()) == input);
    CHECK(packed.size() <= input.size() + input.size() / 32 + 1);  // literals cost one byte in 32
  }
  // Copies are found: a run compresses to under 2% (a 264-byte copy per 3 bytes).
  CHECK(reg::detail::lzfCompress(std::string(10000, 'z')).size() < 200);
  // The 300 repeated bytes cost a few copies, not 300 literals.
  CHECK(reg::detail::lzfCompress(far_repeat).size() < reg::detail::lzfCompress(noise.substr(0, 8192)).size() + 12);
}

TEST_CASE("LZF data cut short, copying from before the output, or of another size than declared is refused") {
  using reg::detail::lzfDecompress;
  CHECK_THAT(lzfErrorOf("\x05" "abc", 6), Contains("truncated: the item at byte 0 needs 6 more bytes, 3 left"));
  CHECK_THAT(lzfErrorOf(std::string("\x00" "a\xe0", 3), 20), Contains("truncated: the item at byte 2 needs 2"));
  CHECK_THAT(lzfErrorOf(std::string("\x00" "a\x20", 3), 4), Contains("truncated: the item at byte 2 needs 1"));
  // 0x20 0x05: copy 3 bytes from 6 back, with 1 byte written.
  CHECK_THAT(lzfErrorOf(std::string("\x00" "a\x20\x05", 4), 4),
             Contains("copy at byte 2 reaches 6 bytes back, before the start of the output (1 bytes written)"));
  CHECK_THAT(lzfErrorOf(std::string("\x20\x00", 2), 3), Contains("reaches 1 bytes back"));
  CHECK_THAT(lzfErrorOf(std::string("\x02" "abc", 4), 2), Contains("writes past the 2 bytes declared"));
  CHECK_THAT(lzfErrorOf(std::string("\x02" "abc", 4), 5), Contains("decompresses to 3 bytes, 5 declared"));
  // The smallest valid copy: a, then 3 bytes from 1 back.
  CHECK(lzfDecompress(std::string("\x00" "a\x20\x00", 4), 4) == "aaaa");
}

TEST_CASE("compressed binary PCD round-trips xyz, xyz+intensity and every attribute") {
  tslam::test::TempDir dir;
  reg::PointCloud all = scanCloud(2000);
  all.positions[17].x() = std::numeric_limits<float>::quiet_NaN();  // written, dropped and counted on reading
  reg::PointCloud xyzi = positionsOnly(all);
  xyzi.intensities = all.intensities;
  const std::vector<std::tuple<const char*, reg::PointCloud, Kept>> cases{
      {"xyz.pcd", positionsOnly(all), Kept{}},
      {"xyzi.pcd", xyzi, Kept{false, true, false, false}},
      {"all.pcd", all, Kept{true, true, true, true}},
      {"empty.pcd", reg::PointCloud{}, Kept{}}};
  for (const auto& [name, cloud, kept] : cases) {
    INFO(name);
    reg::writeCloud(dir / name, cloud, reg::CloudFormat::PcdBinaryCompressed);
    CHECK_THAT(tslam::test::readFile(dir / name), Contains("\nDATA binary_compressed\n"));
    requireSamePoints(reg::readCloud(dir / name), cloud, kept);
  }
  reg::writeCloud(dir / "all_binary.pcd", all, reg::CloudFormat::PcdBinary);
  CHECK(fs::file_size(dir / "all.pcd") < fs::file_size(dir / "all_binary.pcd") * 3 / 4);
}

#ifdef TSLAM_PCL_PCD_CONVERT
namespace {

// Runs PCL's converter (pcl_pcd_convert.cpp); its output is in `log`.
bool pclConvert(const std::string& mode, const fs::path& in, const fs::path& out, const fs::path& log) {
  // PCL's own allocations are not ours to check under the sanitizer presets.
  const std::string cmd = "ASAN_OPTIONS=detect_leaks=0 '" + std::string(TSLAM_PCL_PCD_CONVERT) + "' " + mode + " " +
                          tslam::test::quoted(in) + " " + tslam::test::quoted(out) + " >" +
                          tslam::test::quoted(log) + " 2>&1";
  return std::system(cmd.c_str()) == 0;
}

}  // namespace
#endif

TEST_CASE("a compressed PCD written by PCL is read point for point") {
#ifndef TSLAM_PCL_PCD_CONVERT
  TSLAM_SKIP("PCL not found at configure time (toolchains/install-deps.sh --peers installs it)");
#else
  tslam::test::TempDir dir;
  reg::PointCloud cloud = scanCloud(3000);
  cloud.positions[5].z() = std::numeric_limits<float>::infinity();
  reg::writeCloud(dir / "input.pcd", cloud, reg::CloudFormat::PcdBinary);
  // PointXYZINormal's curvature is a field our reader skips.
  for (const auto& [mode, kept] : {std::pair{"xyz", Kept{}}, {"xyzi", Kept{false, true, false, false}},
                                   {"xyzinormal", Kept{true, true, false, false}}, {"cloud2", Kept{true, true, true, true}}}) {
    INFO(mode);
    const fs::path out = dir / (std::string("pcl_") + mode + ".pcd");
    REQUIRE(pclConvert(mode, dir / "input.pcd", out, dir / "log"));
    const std::string bytes = tslam::test::readFile(out);
    REQUIRE_THAT(bytes, Contains("\nDATA binary_compressed\n"));
    // PCL's LZF found copies: the reader went through back-references, not literals only.
    std::uint32_t sizes[2];
    std::memcpy(sizes, bytes.data() + bytes.find("binary_compressed\n") + 18, sizeof sizes);
    CHECK(sizes[0] < sizes[1] * 3 / 4);
    requireSamePoints(reg::readCloud(out), cloud, kept);
  }
#endif
}

TEST_CASE("our compressed PCD is read back by PCL point for point") {
#ifndef TSLAM_PCL_PCD_CONVERT
  TSLAM_SKIP("PCL not found at configure time (toolchains/install-deps.sh --peers installs it)");
#else
  tslam::test::TempDir dir;
  const reg::PointCloud cloud = scanCloud(3000);
  reg::writeCloud(dir / "ours.pcd", cloud, reg::CloudFormat::PcdBinaryCompressed);
  // PCL decompresses ours and writes it uncompressed: PCL's reading, not ours, is checked.
  REQUIRE(pclConvert("binary", dir / "ours.pcd", dir / "by_pcl.pcd", dir / "log"));
  const std::string log = tslam::test::readFile(dir / "log");
  INFO(log);
  CHECK(log.find("rror") == std::string::npos);
  REQUIRE_THAT(tslam::test::readFile(dir / "by_pcl.pcd"), Contains("\nDATA binary\n"));
  requireSamePoints(reg::readCloud(dir / "by_pcl.pcd"), cloud, Kept{true, true, true, true});
#endif
}

TEST_CASE("hostile compressed PCDs are errors naming the file and what is wrong") {
  tslam::test::TempDir dir;
  const std::string twelve(12, '\0');
  const std::string lit12 = "\x0b" + twelve;  // 12 literal bytes: one point at the origin
  std::string no_sizes = compressedPcd(1, 13, 12, "");
  no_sizes.resize(no_sizes.size() - 5);  // 3 of the 8 size bytes
  const std::vector<std::pair<std::string, std::string>> cases{
      {compressedPcd(1000000000000, 13, 12, lit12),
       "POINTS 1000000000000 x 12 bytes per point do not match the uncompressed size 12"},
      {compressedPcd(2, 13, 12, lit12), "POINTS 2 x 12 bytes per point do not match the uncompressed size 12"},
      {compressedPcd(1, 13, 12, lit12, "3"), "WIDTH 3 x HEIGHT 1 is not POINTS 1"},
      {compressedPcd(1, 13, 12, lit12.substr(0, 9)), "truncated: binary_compressed declares 13 compressed bytes"},
      {no_sizes, "truncated: binary_compressed needs its compressed and uncompressed sizes, 3 bytes"},
      {compressedPcd(100000000, 4, 1200000000, std::string("\x00\x01\xe0\xff", 4)),
       "4 compressed bytes cannot hold the uncompressed size 1200000000"},
      {compressedPcd(1, 3, 12, std::string("\x00\x01\x21\x07", 3)), "the item at byte 2 needs 1 more bytes"},
      {compressedPcd(1, 4, 12, std::string("\x00\x01\x20\x05", 4)),
       "reaches 6 bytes back, before the start of the output (1 bytes written)"},
      {compressedPcd(1, 4, 12, "\x02" "abc"), "decompresses to 3 bytes, 12 declared"},
  };
  int n = 0;
  for (const auto& [content, expected] : cases) {
    const fs::path path = dir / ("hostile" + std::to_string(n++) + ".pcd");
    tslam::test::writeFile(path, content);
    INFO(expected);
    CHECK_THAT(errorOf(path), Contains(path.filename().string()) && Contains(expected));
  }
  // Our own file cut anywhere in its data.
  reg::writeCloud(dir / "cut.pcd", scanCloud(500), reg::CloudFormat::PcdBinaryCompressed);
  fs::resize_file(dir / "cut.pcd", fs::file_size(dir / "cut.pcd") - 5);
  CHECK_THAT(errorOf(dir / "cut.pcd"), Contains("cut.pcd") && Contains("truncated"));
}
