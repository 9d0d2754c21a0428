// The hostile inputs of tests/hostile/inputs/ (make_inputs.py says how each
// was made): every one gives an error naming the file and what is wrong, none
// crashes, and none makes a reader allocate more than the file can hold.
#include <sys/resource.h>

#include <catch2/catch.hpp>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>

#include "test_support.hpp"
#include "tslam/app/evaluation.hpp"
#include "tslam/hal/carmen/carmen_log.hpp"
#include "tslam/hal/log/mcap_reader.hpp"
#include "tslam/hal/log/recover.hpp"
#include "tslam/registration/cloud_io.hpp"

using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {

fs::path input(const std::string& name) { return fs::path(TSLAM_HOSTILE_INPUTS) / name; }

// Peak resident memory of this process, MiB.
double peakRssMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

std::string cloudError(const std::string& name) {
  try {
    tslam::registration::readCloud(input(name));
  } catch (const tslam::registration::CloudFileError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("hostile cloud headers are named errors, not crashes or huge allocations") {
  const std::vector<std::pair<std::string, std::string>> cases{
      {"pcd_count_zero_ascii.pcd", "field 'z' has COUNT 0"},
      {"pcd_count_zero_binary.pcd", "field 'x' has COUNT 0"},
      {"pcd_points_product_wrap.pcd", "truncated: 1537228672809129302 points of 12 bytes"},
      {"pcd_count_product_wrap.pcd", "field 'z' has COUNT 4611686018427387904"},
      {"pcd_points_bomb.pcd", "truncated: 100000000 points declared, 1 found"},
      {"pcd_points_not_integer.pcd", "POINTS '1e30' is not a non-negative integer"},
      {"pcd_compressed_points_bomb.pcd", "POINTS 1000000000000 x 12 bytes per point do not match the uncompressed"},
      {"pcd_compressed_expansion_bomb.pcd", "4 compressed bytes cannot hold the uncompressed size 1200000000"},
      {"pcd_compressed_copy_before_start.pcd", "reaches 6 bytes back, before the start of the output"},
      {"pcd_compressed_truncated.pcd", "truncated: binary_compressed declares 13 compressed bytes, the file has 7"},
      {"ply_vertex_product_wrap.ply", "truncated: 1537228672809129302 vertices of 12 bytes"},
      {"ply_vertex_not_integer.ply", "vertex count '1e30' is not a non-negative integer"},
      {"ply_vertex_bomb.ply", "truncated: 100000000 vertices declared, 1 found"},
  };
  const double rss_before = peakRssMiB();
  for (const auto& [name, expected] : cases) {
    INFO(name);
    CHECK_THAT(cloudError(name), Contains(name) && Contains(expected));
  }
  // 1e8 declared points reserved up front took 1.2 GB.
  CHECK(peakRssMiB() - rss_before < 64.0);
}

TEST_CASE("a summary index whose offset plus length wraps past 2^64 is outside the file") {
  for (const std::string crc : {"", "_crc0"}) {  // a valid summary CRC, and 0: "not checked"
    INFO(crc);
    const tslam::hal::log::McapReader reader(input("mcap_chunk_index_wrap" + crc + ".mcap"));
    REQUIRE(reader.chunkIndexes().size() == 1);
    CHECK_THROWS_WITH(reader.readChunk(reader.chunkIndexes()[0]), Contains("lies outside the file"));
    CHECK_THROWS_WITH(tslam::hal::log::McapReader(input("mcap_metadata_index_wrap" + crc + ".mcap")),
                      Contains("mcap_metadata_index_wrap") && Contains("metadata index points outside the file"));
  }
}

TEST_CASE("a chunk claiming 12 GiB uncompressed is refused before allocating, and recover keeps the good chunks") {
  for (const std::string codec : {"zstd", "lz4", "none"}) {
    INFO(codec);
    const auto path = input("mcap_chunk_size_bomb_" + codec + ".mcap");
    const double rss_before = peakRssMiB();
    const tslam::hal::log::McapReader reader(path);
    REQUIRE(reader.chunkIndexes().size() == 1);
    CHECK_THROWS_WITH(reader.readChunk(reader.chunkIndexes()[0]), Contains("12884901888"));
    tslam::test::TempDir dir;
    const auto report = tslam::hal::log::recoverLog(path, dir / "fixed.mcap");
    CHECK(report.chunks == 2);
    CHECK(report.messages == 6);
    REQUIRE(report.corrupt.size() == 1);
    CHECK_THAT(report.corrupt[0].reason, Contains("12884901888"));
    CHECK(peakRssMiB() - rss_before < 64.0);  // was 3.1 GB for a 4 MB file
    const tslam::hal::log::McapReader fixed(dir / "fixed.mcap");
    CHECK(fixed.statistics().message_count == 6);
  }
}

TEST_CASE("a CARMEN stamp past what int64 nanoseconds hold is a bad line, not a wrapped time") {
  // fuzz_carmen: 9762052857 s overflowed the nanoseconds (UBSan) and was kept.
  const auto log = tslam::hal::carmen::readLog(input("carmen_stamp_overflow.clf"));
  REQUIRE(log.odometry.size() == 2);
  CHECK(tslam::hal::toNanoseconds(log.odometry[0].stamp) == 976052857337284000);
  CHECK(tslam::hal::toNanoseconds(log.odometry[1].stamp) == std::numeric_limits<std::int64_t>::max());
  REQUIRE(log.bad_lines.size() == 2);
  CHECK(log.bad_lines[0].line == 2);
  CHECK_THAT(log.bad_lines[0].reason, Contains("ipc_timestamp is '9762052857.0': not a timestamp"));
  CHECK(log.bad_lines[1].line == 4);
}

TEST_CASE("a TUM or relations stamp past int64 nanoseconds is a named error, not a wrapped time") {
  namespace eval = tslam::app::eval;
  CHECK_THROWS_WITH(eval::readTumTrajectory(input("tum_stamp_overflow.tum")),
                    Contains("tum_stamp_overflow.tum:2") && Contains("'9305031102.475304': out of range"));
  CHECK_THROWS_WITH(eval::readRelations(input("relations_stamp_overflow.txt")),
                    Contains("relations_stamp_overflow.txt:1") && Contains("timestamp1") && Contains("out of range"));
}

TEST_CASE("retiming a CARMEN log whose stamps sum past int64 nanoseconds averages them exactly") {
  // fuzz_carmen: the window sums of 0, 9e18, 9e18 ns overflowed (UBSan).
  auto log = tslam::hal::carmen::readLog(input("carmen_retime_overflow.clf"));
  REQUIRE(log.odometry.size() == 3);
  tslam::hal::carmen::retimeInFileOrder(log, 5);
  CHECK(tslam::hal::toNanoseconds(log.odometry[0].stamp) == 0);
  CHECK(tslam::hal::toNanoseconds(log.odometry[1].stamp) == 6'000'000'000'000'000'000);
  CHECK(tslam::hal::toNanoseconds(log.odometry[2].stamp) == 9'000'000'000'000'000'000);
}
