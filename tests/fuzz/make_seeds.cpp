// Writes the seed corpora of the fuzz targets at run time (never committed):
// our own outputs (a few seconds of the simulator through each encoder and
// the field log writer, the default configuration, small clouds in every
// format) and, when TSLAM_DATA_DIR is given, the heads of the real g2o and
// CARMEN files and a slice of the KITTI scan.
//   tslam_fuzz_seeds OUT_DIR [DATA_DIR]    -> OUT_DIR/<target>/seed_*
#include <bzlib.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>

#include "tslam/app/config.hpp"
#include "tslam/app/evaluation.hpp"
#include "tslam/app/site.hpp"
#include "tslam/hal/codec/wheel_can.hpp"
#include "tslam/hal/codec/xsens_mt.hpp"
#include "tslam/hal/devices/slcan.hpp"
#include "tslam/hal/log/mcap_writer.hpp"
#include "tslam/hal/log/message_codec.hpp"
#include "tslam/hal/sim/simulator.hpp"
#include "tslam/registration/cloud_io.hpp"

namespace fs = std::filesystem;
namespace hal = tslam::hal;
namespace lg = tslam::hal::log;

namespace {

class Seeds {
 public:
  explicit Seeds(fs::path root) : root_(std::move(root)) {}
  void add(const std::string& target, const std::string& bytes) {
    const fs::path dir = root_ / target;
    fs::create_directories(dir);
    std::ofstream(dir / ("seed_" + std::to_string(count_[target]++)), std::ios::binary) << bytes;
  }
  void addFile(const std::string& target, const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    add(target, s.str());
  }
  std::map<std::string, int> counts() const { return count_; }

 private:
  fs::path root_;
  std::map<std::string, int> count_;
};

std::string bytesOf(const std::vector<std::uint8_t>& v) { return {v.begin(), v.end()}; }

// The simulator's first messages of each kind: codec, VLP-16 and MCAP seeds.
void simulatorSeeds(Seeds& seeds, const fs::path& scratch) {
  tslam::app::Config config;
  config.sim.duration_s = 2.0;
  config.sim.camera.enabled = false;
  config.sim.lidar.output = "packets";
  hal::sim::Simulator sim(config.sim);
  seeds.add("fuzz_site", tslam::app::siteYaml(tslam::app::simulatorSite(sim)));
  std::map<std::size_t, int> per_kind;
  lg::McapWriterOptions options;
  options.chunk_size_bytes = 4096;
  for (const auto compression : {lg::Compression::zstd, lg::Compression::lz4, lg::Compression::none}) {
    options.compression = compression;
    const fs::path log = scratch / ("seed_" + std::string(lg::compressionName(compression)) + ".mcap");
    lg::McapWriter writer(log, options);
    std::map<std::size_t, std::uint16_t> channel_of_kind;
    int written = 0;
    while (written < 40) {
      const auto message = sim.next();
      if (!message) break;
      const std::size_t kind = message->index();
      if (!channel_of_kind.count(kind)) {
        const auto& spec = lg::sensorChannelSpec(kind);
        channel_of_kind[kind] = writer.addChannel({0, writer.addSchema(spec.schema), spec.topic, spec.message_encoding, {}});
      }
      const auto encoded = lg::encodeMessage(*message);
      if (per_kind[kind]++ < 3) seeds.add("fuzz_message_codec", std::string(1, static_cast<char>(kind)) + bytesOf(encoded));
      if (const auto* packet = std::get_if<hal::LidarPacket>(&*message); packet && per_kind[kind] < 4) {
        seeds.add("fuzz_vlp16", bytesOf(packet->bytes));
        seeds.add("fuzz_ros2_cdr", std::string(1, 8) + bytesOf(encoded));  // fuzz_ros2_cdr kind 8: VelodynePacket
      }
      const auto t = static_cast<std::uint64_t>(hal::toNanoseconds(hal::stampOf(*message)));
      writer.write({channel_of_kind[kind], static_cast<std::uint32_t>(written++), t, t, encoded});
    }
    writer.close();
    seeds.addFile("fuzz_mcap_reader", log);
    seeds.addFile("fuzz_mcap_recover", log);
  }
}

// Small ROS 2 messages (fuzz_ros2_cdr: kind byte + CDR) and a bag of them
// in our field log's channels (fuzz_bag_source): a 20-point PointCloud2 per
// 0.1 s and a 4 x 3 RGB-D frame.
void ros2Seeds(Seeds& seeds, const fs::path& scratch) {
  lg::McapWriterOptions options;
  options.chunk_size_bytes = 2048;
  const fs::path bag = scratch / "seed_bag.mcap";
  lg::McapWriter writer(bag, options);
  std::map<std::size_t, std::uint16_t> channel_of_kind;
  for (int i = 0; i < 6; ++i) {
    hal::LidarScan scan;
    scan.stamp = hal::timeFromSeconds(100.0 + 0.1 * i);
    for (int p = 0; p < 20; ++p)
      scan.points.push_back({0.5f * p, 1.0f - 0.1f * i, 0.2f, 7.0f, static_cast<std::uint16_t>(p % 16), 0.001f * p});
    hal::RgbdFrame frame;
    frame.stamp = scan.stamp;
    frame.intrinsics = {4, 3, 2.0, 2.0, 2.0, 1.5};
    frame.rgb.assign(3 * 4 * 3, static_cast<std::uint8_t>(40 * i));
    frame.depth.assign(4 * 3, static_cast<std::uint16_t>(1000 + i));
    for (const hal::SensorMessage& message : {hal::SensorMessage(scan), hal::SensorMessage(frame)}) {
      const std::size_t kind = message.index();
      if (!channel_of_kind.count(kind)) {
        const auto& spec = lg::sensorChannelSpec(kind);
        channel_of_kind[kind] = writer.addChannel({0, writer.addSchema(spec.schema), spec.topic, spec.message_encoding, {}});
      }
      const auto encoded = lg::encodeMessage(message);
      // fuzz_ros2_cdr kinds: 0 PointCloud2, 7 RGBD
      const char cdr_kind = std::holds_alternative<hal::RgbdFrame>(message) ? 7 : 0;
      if (i < 2) seeds.add("fuzz_ros2_cdr", std::string(1, cdr_kind) + bytesOf(encoded));
      const auto t = static_cast<std::uint64_t>(hal::toNanoseconds(scan.stamp));
      writer.write({channel_of_kind[kind], static_cast<std::uint32_t>(i), t, t, encoded});
    }
  }
  writer.close();
  seeds.addFile("fuzz_bag_source", bag);
}

void deviceSeeds(Seeds& seeds) {
  namespace codec = hal::codec;
  std::string lines;
  for (std::uint8_t node : {1, 2, 127}) {
    hal::devices::slcan::SlcanFrame frame{codec::encodeWheelPdo({node, 123456 * node, -300}), false, false};
    lines += hal::devices::slcan::encodeFrame(frame) + "\r";
  }
  seeds.add("fuzz_slcan", lines + "T1FFFFFFF80102030405060708\rr1230\r");
  codec::xsens::MtData2Sample sample;
  sample.packet_counter = 7;
  sample.sample_time_fine = 100000;
  sample.acceleration_m_s2 = Eigen::Vector3f(0.1f, -0.2f, 9.81f);
  sample.rate_of_turn_rad_s = Eigen::Vector3f(0.01f, 0.02f, -0.03f);
  const std::string one = bytesOf(codec::xsens::encodeMessage(codec::xsens::encodeMtData2(sample)));
  seeds.add("fuzz_xsens", one + one);
}

// fuzz_lzf's input: the uncompressed size (2 bytes) and the LZF data of a
// compressed PCD's body (after DATA: compressed size, uncompressed size, data).
void lzfSeed(Seeds& seeds, const fs::path& compressed_pcd) {
  std::ifstream in(compressed_pcd, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  const std::string bytes = s.str();
  const std::string data_line = "DATA binary_compressed\n";
  const std::size_t at = bytes.find(data_line);
  if (at == std::string::npos || bytes.size() < at + data_line.size() + 8) return;
  const std::size_t body = at + data_line.size();
  seeds.add("fuzz_lzf", bytes.substr(body + 4, 2) + bytes.substr(body + 8));
}

void cloudSeeds(Seeds& seeds, const fs::path& scratch, const std::optional<fs::path>& data) {
  namespace reg = tslam::registration;
  reg::PointCloud cloud;
  if (data && fs::exists(*data / "scans/kitti_pair/source.ply")) {
    const auto kitti = reg::readCloud(*data / "scans/kitti_pair/source.ply").cloud;
    for (std::size_t i = 0; i < std::min<std::size_t>(20, kitti.size()); ++i) {
      cloud.positions.push_back(kitti.positions[i]);
      if (kitti.hasIntensities()) cloud.intensities.push_back(kitti.intensities[i]);
    }
  } else {
    for (int i = 0; i < 20; ++i) cloud.positions.emplace_back(0.1f * i, 1.0f, -0.5f * i);
  }
  const std::vector<std::tuple<reg::CloudFormat, const char*, const char*>> formats{
      {reg::CloudFormat::PlyAscii, "fuzz_ply", ".ply"},  {reg::CloudFormat::PlyBinary, "fuzz_ply", ".ply"},
      {reg::CloudFormat::PcdAscii, "fuzz_pcd", ".pcd"},  {reg::CloudFormat::PcdBinary, "fuzz_pcd", ".pcd"},
      {reg::CloudFormat::PcdBinaryCompressed, "fuzz_pcd", ".pcd"}, {reg::CloudFormat::KittiBin, "fuzz_kitti", ".bin"}};
  for (const auto& [format, target, extension] : formats) {
    const fs::path file = scratch / (std::string("seed") + extension);
    reg::writeCloud(file, cloud, format);
    seeds.addFile(target, file);
    if (format == reg::CloudFormat::PcdBinaryCompressed) lzfSeed(seeds, file);
  }
}

std::string head(const fs::path& file, int lines, bool bzip2) {
  std::string text;
  if (bzip2) {
    FILE* f = std::fopen(file.c_str(), "rb");
    if (!f) return {};
    int error = 0;
    BZFILE* bz = BZ2_bzReadOpen(&error, f, 0, 0, nullptr, 0);
    char buffer[65536];
    const int n = error == BZ_OK ? BZ2_bzRead(&error, bz, buffer, sizeof buffer) : 0;
    BZ2_bzReadClose(&error, bz);
    std::fclose(f);
    text.assign(buffer, static_cast<std::size_t>(std::max(n, 0)));
  } else {
    std::ifstream in(file);
    std::ostringstream s;
    s << in.rdbuf();
    text = s.str();
  }
  std::size_t at = 0;
  for (int i = 0; i < lines && at != std::string::npos; ++i) at = text.find('\n', at + 1);
  return at == std::string::npos ? text : text.substr(0, at + 1);
}

void textSeeds(Seeds& seeds, const std::optional<fs::path>& data) {
  seeds.add("fuzz_config", tslam::app::defaultConfigYaml());
  seeds.add("fuzz_config", "run:\n  seed: 3\nsim:\n  world: room\n  duration_s: 5\nlog:\n  enabled: true\n");
  tslam::app::eval::Trajectory trajectory;
  for (int i = 0; i < 5; ++i) {
    tslam::app::eval::StampedPose p;
    p.stamp = hal::timeFromNanoseconds(1'305'031'102'175'304'000 + i * 100'000'000LL);
    p.T_world_robot.translation() << 0.5 * i, 0.1 * i, 0.0;
    trajectory.push_back(p);
  }
  seeds.add("fuzz_tum", tslam::app::eval::formatTumTrajectory(trajectory));
  seeds.add("fuzz_relations", "1305031102.175304 1305031102.275304 0.5 0.1 0 0 0 0.01\n"
                              "1305031102.275304 1305031102.375304 0.5 0.1 0 0 0 -0.02\n");
  seeds.add("fuzz_site",  // docs/formats.md's example, with the optional keys
            "frame: sps-ring-2026\nstation:\n  xyz_m: [10.0, -0.3, 0.0]\n  rpy_deg: [0, 0, 90]\ndoors:\n"
            "  - id: door-01\n    xyz_m: [10, 400, 0.5]\n    rpy_deg: [0, 2, 90]\n    wall_thickness_m: 0.8\n"
            "    sigma_position_m: 0.01\n    sigma_heading_deg: 0.05\nmonitors:\n  - id: mon-001\n"
            "    xyz_m: [12, 150, 1.5]\n    reading_uSv_h: 0.25\n");
  seeds.add("fuzz_g2o", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0 500 0 0 500 0 5000\nFIX 0\n");
  if (!data) return;
  for (const char* g2o : {"intel.g2o", "sphere2500.g2o", "parking-garage.g2o", "tinyGrid3D.g2o"})
    if (fs::exists(*data / "posegraph" / g2o)) seeds.add("fuzz_g2o", head(*data / "posegraph" / g2o, 40, false));
  for (const char* clf : {"intel.clf.bz2", "fr079.clf.bz2", "fr-clinic_robotlaser.clf.bz2"}) {
    const fs::path file = *data / "sequences/radish_2d" / clf;
    if (fs::exists(file)) seeds.add("fuzz_carmen", head(file, 12, true));
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: tslam_fuzz_seeds OUT_DIR [DATA_DIR]\n";
    return 2;
  }
  const fs::path out = argv[1];
  const std::optional<fs::path> data = argc > 2 && fs::exists(argv[2]) ? std::optional<fs::path>(argv[2]) : std::nullopt;
  const fs::path scratch = out / ".scratch";
  fs::create_directories(scratch);
  Seeds seeds(out);
  simulatorSeeds(seeds, scratch);
  deviceSeeds(seeds);
  ros2Seeds(seeds, scratch);
  cloudSeeds(seeds, scratch, data);
  textSeeds(seeds, data);
  fs::remove_all(scratch);
  for (const auto& [target, n] : seeds.counts()) std::cout << target << ": " << n << " seeds\n";
  if (!data) std::cout << "(no data folder: seeds from our own outputs only)\n";
  return 0;
}
