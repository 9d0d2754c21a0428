// The MCAP writer and reader, and the message encodings, against each other.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <limits>
#include <fstream>

#include "log_samples.hpp"
#include "test_support.hpp"
#include "tslam/hal/log/mcap_reader.hpp"
#include "tslam/hal/log/mcap_writer.hpp"

using namespace tslam::hal;
using namespace tslam::hal::log;
using tslam::test::everyMessageType;
using tslam::test::sameMessage;

namespace {

// Writes `rounds` of every message type, one channel per type; returns the messages written.
std::vector<Message> writeSampleLog(const std::filesystem::path& path, Compression compression, int rounds,
                                    std::size_t chunk_size = 4096) {
  McapWriterOptions options;
  options.compression = compression;
  options.chunk_size_bytes = chunk_size;
  McapWriter writer(path, options);
  std::vector<std::uint16_t> ids;
  for (std::size_t k = 0; k < kSensorKinds; ++k) {
    const ChannelSpec& spec = sensorChannelSpec(k);
    const auto schema = writer.addSchema(spec.schema);
    ids.push_back(writer.addChannel({0, schema, spec.topic, spec.message_encoding, {{"k", std::to_string(k)}}}));
  }
  std::vector<Message> written;
  for (int i = 0; i < rounds; ++i) {
    const auto messages = everyMessageType(i);
    for (std::size_t k = 0; k < messages.size(); ++k) {
      const auto t = static_cast<std::uint64_t>(toNanoseconds(stampOf(messages[k])));
      written.push_back({ids[k], static_cast<std::uint32_t>(i), t, t, encodeMessage(messages[k])});
      writer.write(written.back());
    }
  }
  writer.addMetadata({"run", {{"robot", "r1"}, {"seed", "7"}}});
  writer.close();
  return written;
}

template <class T>
T roundTrip(const SensorMessage& m) {
  return std::get<T>(decodeMessage(m.index(), encodeMessage(m), stampOf(m), "test"));
}

bool sameRecord(const Message& a, const Message& b) {
  return a.channel_id == b.channel_id && a.sequence == b.sequence && a.log_time == b.log_time &&
         a.publish_time == b.publish_time && a.data == b.data;
}

}  // namespace

TEST_CASE("every sensor message type survives encode/decode exactly") {
  const auto messages = everyMessageType(3);
  REQUIRE(messages.size() == kSensorKinds);
  for (std::size_t k = 0; k < messages.size(); ++k) {
    INFO("type " << k << " on " << sensorChannelSpec(k).topic);
    REQUIRE(messages[k].index() == k);
    const auto bytes = encodeMessage(messages[k]);
    const SensorMessage back = decodeMessage(k, bytes, stampOf(messages[k]), "test");
    CHECK(sameMessage(back, messages[k]));
  }
  // Field by field for the types whose encoding could hide a dropped field.
  const auto imu = roundTrip<ImuSample>(messages[1]);
  CHECK(std::isnan(imu.angular_velocity_rad_s.y()));
  CHECK(imu.linear_acceleration_m_s2 == std::get<ImuSample>(messages[1]).linear_acceleration_m_s2);
  const auto scan = roundTrip<LidarScan>(messages[2]);
  const auto& scan_in = std::get<LidarScan>(messages[2]);
  REQUIRE(scan.points.size() == scan_in.points.size());
  CHECK(scan.points[7].ring == scan_in.points[7].ring);
  CHECK(scan.points[7].time_offset_s == scan_in.points[7].time_offset_s);
  CHECK(scan.points[7].z == scan_in.points[7].z);
  const auto frame = roundTrip<RgbdFrame>(messages[4]);
  CHECK(frame.valid());
  CHECK(frame.depth == std::get<RgbdFrame>(messages[4]).depth);
  CHECK(frame.intrinsics.fy == 524.25);
  const auto ticks = roundTrip<EncoderTicks>(messages[0]);
  CHECK(ticks.position_ticks == std::get<EncoderTicks>(messages[0]).position_ticks);
  const auto door = roundTrip<LandmarkEvent>(messages[7]);
  CHECK(door.T_robot_landmark.matrix() == std::get<LandmarkEvent>(messages[7]).T_robot_landmark.matrix());
}

TEST_CASE("undecodable message data is a LogError naming where, never a crash") {
  const std::vector<std::uint8_t> garbage{'{', 'x', 0xFF, 1, 2};
  for (std::size_t k = 0; k < kSensorKinds; ++k) {
    if (k == 3) continue;  // raw packets: any bytes are a packet
    INFO(sensorChannelSpec(k).topic);
    CHECK_THROWS_WITH(decodeMessage(k, garbage, Time{}, "file.mcap: /x #3"), Catch::Contains("file.mcap: /x #3"));
  }
  const auto scan = encodeMessage(everyMessageType(0)[2]);
  const std::vector<std::uint8_t> short_scan(scan.begin(), scan.end() - 1);
  CHECK_THROWS_WITH(decodeMessage(2, short_scan, Time{}, "s"),
                    Catch::Contains("s: bad sensor_msgs/msg/PointCloud2") && Catch::Contains("is_dense"));
}

// The binary layouts logs had before LIDAR and camera became ROS 2 messages.
std::vector<std::uint8_t> legacyScan(const LidarScan& scan) {
  std::vector<std::uint8_t> out(4);
  const auto count = static_cast<std::uint32_t>(scan.points.size());
  std::memcpy(out.data(), &count, 4);
  for (const LidarPoint& p : scan.points) {
    std::uint8_t point[22];
    const float xyzi[4] = {p.x, p.y, p.z, p.intensity};
    std::memcpy(point, xyzi, 16);
    std::memcpy(point + 16, &p.ring, 2);
    std::memcpy(point + 18, &p.time_offset_s, 4);
    out.insert(out.end(), point, point + 22);
  }
  return out;
}

std::vector<std::uint8_t> legacyFrame(const RgbdFrame& f) {
  std::vector<std::uint8_t> out;
  const auto put = [&out](const auto& v) {
    const auto* b = reinterpret_cast<const std::uint8_t*>(&v);
    out.insert(out.end(), b, b + sizeof v);
  };
  const CameraIntrinsics& k = f.intrinsics;
  put(std::int32_t{k.width});
  put(std::int32_t{k.height});
  for (const double v : {k.fx, k.fy, k.cx, k.cy, k.depth_scale_m}) put(v);
  put(static_cast<std::uint32_t>(f.rgb.size()));
  put(static_cast<std::uint32_t>(f.depth.size()));
  out.insert(out.end(), f.rgb.begin(), f.rgb.end());
  const auto* depth = reinterpret_cast<const std::uint8_t*>(f.depth.data());
  out.insert(out.end(), depth, depth + 2 * f.depth.size());
  return out;
}

TEST_CASE("logs from before the ROS 2 encodings still decode: binary scans, packets and frames") {
  const auto messages = everyMessageType(3);
  const auto& scan = std::get<LidarScan>(messages[2]);
  const auto& packet = std::get<LidarPacket>(messages[3]);
  const auto& frame = std::get<RgbdFrame>(messages[4]);
  const Channel lidar{1, 1, "/lidar", kBinaryEncoding, {}}, packets{2, 2, "/lidar_packets", kBinaryEncoding, {}},
      camera{3, 3, "/camera", kBinaryEncoding, {}};
  for (const Channel* c : {&lidar, &packets, &camera}) CHECK(sensorKindOf(*c));
  const auto back_scan = std::get<LidarScan>(decodeMessage(lidar, legacyScan(scan), scan.stamp, "old.mcap"));
  REQUIRE(back_scan.points.size() == scan.points.size());
  CHECK(back_scan.points.back().time_offset_s == scan.points.back().time_offset_s);
  CHECK(std::get<LidarPacket>(decodeMessage(packets, packet.bytes, packet.stamp, "old.mcap")).bytes == packet.bytes);
  const auto back_frame = std::get<RgbdFrame>(decodeMessage(camera, legacyFrame(frame), frame.stamp, "old.mcap"));
  CHECK(back_frame.depth == frame.depth);
  CHECK(back_frame.rgb == frame.rgb);
  CHECK_THROWS_WITH(decodeMessage(Channel{4, 4, "/other", kBinaryEncoding, {}}, packet.bytes, Time{}, "old.mcap"),
                    Catch::Contains("old.mcap: /other (x-tslam-binary) is no sensor stream"));
}

TEST_CASE("the ROS 2 encodings keep every point, the camera's images and intrinsics exactly") {
  const auto messages = everyMessageType(5);
  LidarScan scan = std::get<LidarScan>(messages[2]);
  scan.points.front().x = std::numeric_limits<float>::quiet_NaN();  // a sensor's no-return, kept as given
  const auto back = std::get<LidarScan>(decodeMessage(2, encodeMessage(scan), scan.stamp, "t"));
  REQUIRE(back.points.size() == scan.points.size());
  CHECK(std::isnan(back.points.front().x));
  for (std::size_t i = 1; i < scan.points.size(); ++i) {
    CHECK(back.points[i].y == scan.points[i].y);
    CHECK(back.points[i].ring == scan.points[i].ring);
    CHECK(back.points[i].time_offset_s == scan.points[i].time_offset_s);
  }
  const auto& frame = std::get<RgbdFrame>(messages[4]);
  const auto f = std::get<RgbdFrame>(decodeMessage(4, encodeMessage(frame), frame.stamp, "t"));
  CHECK(f.rgb == frame.rgb);
  CHECK(f.depth == frame.depth);
  CHECK(f.intrinsics.fx == frame.intrinsics.fx);
  CHECK(f.intrinsics.cy == frame.intrinsics.cy);
  LidarPacket odd = std::get<LidarPacket>(messages[3]);
  odd.bytes.resize(100);
  CHECK_THROWS_WITH(encodeMessage(odd), Catch::Contains("100 bytes"));
}

TEST_CASE("writer and reader agree on records, statistics and indexes for every compression") {
  for (const Compression c : {Compression::zstd, Compression::lz4, Compression::none}) {
    INFO("compression " << compressionName(c));
    tslam::test::TempDir dir;
    const auto written = writeSampleLog(dir / "a.mcap", c, 40);
    const McapReader reader(dir / "a.mcap");
    CHECK(reader.profile() == "x-tslam");
    CHECK(reader.channels().size() == kSensorKinds);
    CHECK(reader.schemas().size() == kSensorKinds);
    CHECK(reader.channelByTopic("/imu")->metadata.at("k") == "1");
    const Schema& lidar = reader.schemas().at(reader.channelByTopic("/lidar")->schema_id);
    CHECK(lidar.name == "sensor_msgs/msg/PointCloud2");
    CHECK(lidar.encoding == "ros2msg");
    CHECK(reader.channelByTopic("/lidar")->message_encoding == "cdr");
    const Statistics& s = reader.statistics();
    CHECK(s.message_count == written.size());
    CHECK(s.chunk_count == reader.chunkIndexes().size());
    CHECK(s.chunk_count > 5);
    CHECK(s.channel_message_counts.at(reader.channelByTopic("/gpio")->id) == 40);
    CHECK(s.message_start_time == 1);
    CHECK(s.message_end_time == 2'000'000'000ULL * 39 + 8);
    REQUIRE(reader.metadata().size() == 1);
    CHECK(reader.metadata()[0].entries.at("seed") == "7");
    for (const auto& chunk : reader.chunkIndexes()) CHECK(chunk.compression == c);

    // File order through the chunks.
    std::vector<Message> in_file;
    for (const auto& chunk : reader.chunkIndexes())
      for (auto& m : reader.readChunk(chunk)) in_file.push_back(std::move(m));
    REQUIRE(in_file.size() == written.size());
    for (std::size_t i = 0; i < written.size(); ++i) REQUIRE(sameRecord(in_file[i], written[i]));

    // Time order through the cursor: sorted, stable for ties, complete.
    std::vector<Message> expected = written;
    std::stable_sort(expected.begin(), expected.end(),
                     [](const Message& a, const Message& b) { return a.log_time < b.log_time; });
    MessageCursor cursor(reader);
    for (const Message& e : expected) {
      const auto m = cursor.next();
      REQUIRE(m);
      REQUIRE(sameRecord(*m, e));
    }
    CHECK_FALSE(cursor.next());
  }
}

TEST_CASE("the reader refuses a cut file with a pointer to recover, and a corrupt summary") {
  tslam::test::TempDir dir;
  writeSampleLog(dir / "a.mcap", Compression::zstd, 10);
  std::string bytes = tslam::test::readFile(dir / "a.mcap");
  tslam::test::writeFile(dir / "cut.mcap", bytes.substr(0, bytes.size() / 2));
  CHECK_THROWS_WITH(McapReader(dir / "cut.mcap"), Catch::Contains("log recover"));
  tslam::test::writeFile(dir / "junk.mcap", "hello, world: not a log");
  CHECK_THROWS_WITH(McapReader(dir / "junk.mcap"), Catch::Contains("not an MCAP file"));
  CHECK_THROWS_WITH(McapReader(dir / "missing.mcap"), Catch::Contains("missing.mcap"));

  const McapReader good(dir / "a.mcap");
  const std::size_t summary_byte = bytes.size() - 40;  // inside the summary offsets
  bytes[summary_byte] = static_cast<char>(bytes[summary_byte] ^ 0x5A);
  tslam::test::writeFile(dir / "bad.mcap", bytes);
  CHECK_THROWS_WITH(McapReader(dir / "bad.mcap"), Catch::Contains("summary CRC mismatch"));
}

TEST_CASE("a corrupt chunk is reported with its offset when read") {
  tslam::test::TempDir dir;
  writeSampleLog(dir / "a.mcap", Compression::lz4, 10);
  const ChunkIndex chunk = McapReader(dir / "a.mcap").chunkIndexes().at(2);
  std::string bytes = tslam::test::readFile(dir / "a.mcap");
  bytes[chunk.chunk_start_offset + chunk.chunk_length - 20] ^= 0x01;
  tslam::test::writeFile(dir / "a.mcap", bytes);
  const McapReader reader(dir / "a.mcap");
  CHECK_NOTHROW(reader.readChunk(reader.chunkIndexes().at(1)));
  CHECK_THROWS_WITH(reader.readChunk(reader.chunkIndexes().at(2)),
                    Catch::Contains("offset " + std::to_string(chunk.chunk_start_offset)));
}
