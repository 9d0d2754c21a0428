// Recovery of cut, corrupt and killed recordings.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <thread>

#include "log_samples.hpp"
#include "test_support.hpp"
#include "tslam/hal/log/mcap_reader.hpp"
#include "tslam/hal/log/recorder.hpp"
#include "tslam/hal/log/recover.hpp"

using namespace tslam::hal;
using namespace tslam::hal::log;
using tslam::test::readFile;
using tslam::test::writeFile;

namespace {

// A log of IMU samples and LIDAR packets in many small chunks.
void writeLog(const std::filesystem::path& path, Compression compression, int count) {
  McapWriterOptions options;
  options.compression = compression;
  options.chunk_size_bytes = 16 * 1024;
  McapWriter writer(path, options);
  const auto imu_schema = writer.addSchema(sensorChannelSpec(1).schema);
  const auto imu = writer.addChannel({0, imu_schema, "/imu", kJsonEncoding, {}});
  const auto packet_schema = writer.addSchema(sensorChannelSpec(3).schema);
  const auto packets = writer.addChannel({0, packet_schema, "/lidar_packets", kBinaryEncoding, {}});
  for (int i = 0; i < count; ++i) {
    const auto s = tslam::test::sampleImu(i);
    const auto t = static_cast<std::uint64_t>(toNanoseconds(s.stamp));
    writer.write({imu, static_cast<std::uint32_t>(i), t, t, encodeMessage(s)});
    const auto p = tslam::test::samplePacket(i);
    const auto tp = static_cast<std::uint64_t>(toNanoseconds(p.stamp));
    writer.write({packets, static_cast<std::uint32_t>(i), tp, tp, p.bytes});
  }
  writer.close();
}

// Messages of the chunks that end at or before `cut`.
std::uint64_t messagesBefore(const McapReader& reader, std::uint64_t cut) {
  std::uint64_t n = 0;
  for (const auto& chunk : reader.chunkIndexes())
    if (chunk.chunk_start_offset + chunk.chunk_length <= cut) n += reader.readChunk(chunk).size();
  return n;
}

// Every recovered message is the one written with its sequence number.
void checkContents(const std::filesystem::path& path) {
  const McapReader reader(path);
  MessageCursor cursor(reader);
  while (auto m = cursor.next()) {
    const std::string& topic = reader.channels().at(m->channel_id).topic;
    const int i = static_cast<int>(m->sequence);
    if (topic == "/imu") REQUIRE(m->data == encodeMessage(tslam::test::sampleImu(i)));
    if (topic == "/lidar_packets")  // written raw by writeLog, as CDR by the Recorder
      REQUIRE(std::get<LidarPacket>(decodeMessage(reader.channels().at(m->channel_id), m->data, Time{}, "t")).bytes ==
              tslam::test::samplePacket(i).bytes);
  }
}

}  // namespace

TEST_CASE("a complete log recovers to the same messages") {
  tslam::test::TempDir dir;
  writeLog(dir / "in.mcap", Compression::zstd, 500);
  const auto report = recoverLog(dir / "in.mcap", dir / "out.mcap");
  CHECK(report.had_data_end);
  CHECK_FALSE(report.truncated_at);
  CHECK(report.corrupt.empty());
  CHECK(report.messages == 1000);
  CHECK(McapReader(dir / "out.mcap").statistics().message_count == 1000);
  checkContents(dir / "out.mcap");
  CHECK_THROWS_WITH(recoverLog(dir / "in.mcap", dir / "in.mcap"), Catch::Contains("not overwrite"));
}

TEST_CASE("a log cut at any point recovers every chunk that was complete") {
  tslam::test::TempDir dir;
  for (const Compression c : {Compression::zstd, Compression::lz4}) {
    writeLog(dir / "in.mcap", c, 400);
    const McapReader original(dir / "in.mcap");
    const std::string bytes = readFile(dir / "in.mcap");
    const std::size_t cuts = 37;
    for (std::size_t k = 0; k <= cuts; ++k) {
      const std::size_t cut = 8 + (bytes.size() - 8) * k / cuts;
      INFO(compressionName(c) << " cut at " << cut << " of " << bytes.size());
      writeFile(dir / "cut.mcap", bytes.substr(0, cut));
      const auto report = recoverLog(dir / "cut.mcap", dir / "fixed.mcap");
      CHECK(report.corrupt.empty());
      CHECK(report.messages == messagesBefore(original, cut));
      CHECK(report.truncated_at.has_value() == (!report.had_data_end && cut < bytes.size()));
      const McapReader fixed(dir / "fixed.mcap");
      CHECK(fixed.statistics().message_count == report.messages);
      checkContents(dir / "fixed.mcap");
    }
  }
}

TEST_CASE("corrupt bytes in a chunk are reported with its offset and the rest is recovered") {
  tslam::test::TempDir dir;
  writeLog(dir / "in.mcap", Compression::zstd, 400);
  const McapReader original(dir / "in.mcap");
  REQUIRE(original.chunkIndexes().size() > 6);
  const ChunkIndex bad = original.chunkIndexes()[3];
  const std::uint64_t lost = original.readChunk(bad).size();
  std::string bytes = readFile(dir / "in.mcap");

  SECTION("payload bytes: the CRC or the decompressor catches it") {
    for (int k = 0; k < 8; ++k) bytes[bad.chunk_start_offset + bad.chunk_length / 2 + k] ^= 0x33;
  }
  SECTION("the record length: recovery resynchronises on the next chunk") {
    bytes[bad.chunk_start_offset + 5] = 0x40;  // length's 5th byte: terabytes
  }
  SECTION("the opcode: recovery resynchronises on the next chunk") { bytes[bad.chunk_start_offset] = 0x77; }
  writeFile(dir / "bad.mcap", bytes);
  const auto report = recoverLog(dir / "bad.mcap", dir / "fixed.mcap");
  REQUIRE(report.corrupt.size() == 1);
  CHECK(report.corrupt[0].offset == bad.chunk_start_offset);
  CHECK(report.corrupt[0].length >= bad.chunk_length);
  CHECK_FALSE(report.truncated_at);
  CHECK(report.had_data_end);
  CHECK(report.chunks == original.chunkIndexes().size() - 1);
  CHECK(report.messages == 800 - lost);
  checkContents(dir / "fixed.mcap");
}

TEST_CASE("recover refuses a file that is not MCAP at all") {
  tslam::test::TempDir dir;
  writeFile(dir / "x.mcap", "PK\x03\x04 a zip file");
  CHECK_THROWS_WITH(recoverLog(dir / "x.mcap", dir / "y.mcap"), Catch::Contains("not an MCAP file"));
}

TEST_CASE("a recording process killed mid-write is recovered every time") {
  tslam::test::TempDir dir;
  for (int attempt = 0; attempt < 6; ++attempt) {
    const auto path = dir / ("killed" + std::to_string(attempt) + ".mcap");
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
      RecorderConfig config;
      config.flush_interval_s = 0.02;
      config.chunk_size_bytes = 8 * 1024;
      config.min_free_space_mb = 0;
      Recorder recorder(path, config);
      for (int i = 0;; ++i) {
        recorder.record(tslam::test::sampleImu(i));
        recorder.record(tslam::test::samplePacket(i));
        if (i % 50 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    }
    // Killed mid-write: some time after the recorder's first bytes (a loaded
    // machine, or qemu in the cross build, may take long to get there).
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    std::error_code ec;
    while (std::filesystem::file_size(path, ec) == 0 || ec) {
      if (std::chrono::steady_clock::now() > give_up) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(120 + 37 * attempt));
    ::kill(child, SIGKILL);
    int status = 0;
    ::waitpid(child, &status, 0);
    REQUIRE(WIFSIGNALED(status));
    INFO("attempt " << attempt << ": " << std::filesystem::file_size(path) << " bytes");
    CHECK_THROWS_AS(McapReader(path), LogError);  // no summary: it was killed
    const auto report = recoverLog(path, dir / "fixed.mcap");
    CHECK(report.corrupt.empty());
    CHECK(report.messages > 0);
    checkContents(dir / "fixed.mcap");
  }
}
