// tunnelslam log: look into, export from and repair field logs (MCAP).
//   log info FILE                      channels, counts, rates, time span, gaps
//   log export FILE --channel NAME     CSV (JSON channels) or PLY/PCD (LIDAR, RGB-D)
//   log recover IN -o OUT              rebuild a cut or corrupt log
// and tunnelslam record: the configured backends' streams to a log, no SLAM.
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "tslam/app/config.hpp"
#include "tslam/app/field_log.hpp"
#include "tslam/hal/codec/vlp16.hpp"
#include "tslam/hal/log/log_export.hpp"
#include "tslam/hal/log/log_info.hpp"
#include "tslam/hal/log/message_codec.hpp"
#include "tslam/hal/log/recover.hpp"
#include "tslam/registration/cloud_io.hpp"

namespace tslam::app::cli {

namespace {

namespace fs = std::filesystem;
namespace lg = tslam::hal::log;
using hal::log::exactSeconds;

// ---- info ----

double spanSeconds(std::uint64_t first_ns, std::uint64_t last_ns) {
  return last_ns > first_ns ? static_cast<double>(last_ns - first_ns) * 1e-9 : 0.0;
}

nlohmann::json infoJson(const lg::LogInfo& info) {
  nlohmann::json j = {{"file", info.path},
                      {"file_bytes", info.file_bytes},
                      {"profile", info.profile},
                      {"library", info.library},
                      {"messages", info.messages},
                      {"chunks", info.chunks},
                      {"compression", info.compression},
                      {"uncompressed_bytes", info.uncompressed_bytes},
                      {"start_s", static_cast<double>(info.start_ns) * 1e-9},
                      {"end_s", static_cast<double>(info.end_ns) * 1e-9},
                      {"duration_s", spanSeconds(info.start_ns, info.end_ns)},
                      {"channels", nlohmann::json::array()}};
  if (!info.stop_reason.empty()) j["stop_reason"] = info.stop_reason;
  for (const lg::ChannelInfo& c : info.channels) {
    nlohmann::json gaps = nlohmann::json::array();
    for (const lg::TimeGap& g : c.gaps)
      gaps.push_back({{"start_s", static_cast<double>(g.start_ns) * 1e-9}, {"length_s", g.length_s}});
    nlohmann::json cj = {{"topic", c.topic},
                         {"schema", c.schema_name},
                         {"encoding", c.message_encoding},
                         {"messages", c.messages},
                         {"first_s", static_cast<double>(c.first_ns) * 1e-9},
                         {"last_s", static_cast<double>(c.last_ns) * 1e-9},
                         {"rate_hz", c.rate_hz},
                         {"median_interval_s", c.median_interval_s},
                         {"record_bytes", c.record_bytes},
                         {"gap_count", c.gap_count},
                         {"longest_gap_s", c.longest_gap_s},
                         {"gaps", gaps}};
    if (c.dropped) cj["dropped"] = *c.dropped;
    j["channels"].push_back(cj);
  }
  return j;
}

void printInfo(const lg::LogInfo& info, std::ostream& out) {
  const double duration_s = spanSeconds(info.start_ns, info.end_ns);
  out << std::fixed << std::setprecision(2);
  out << "file        " << info.path << " (" << static_cast<double>(info.file_bytes) / 1e6 << " MB, profile "
      << info.profile << ", written by " << info.library << ")\n";
  out << "time span   " << exactSeconds(info.start_ns) << " .. " << exactSeconds(info.end_ns) << " s (" << duration_s
      << " s)\n";
  out << "messages    " << info.messages << " in " << info.chunks << " chunks (" << info.compression << ", "
      << static_cast<double>(info.uncompressed_bytes) / 1e6 << " MB uncompressed";
  if (duration_s > 0) out << ", " << static_cast<double>(info.file_bytes) / duration_s / 1e3 << " kB/s on disk";
  out << ")\n";
  if (!info.stop_reason.empty()) out << "stopped     " << info.stop_reason << "\n";
  out << std::left << std::setw(18) << "topic" << std::right << std::setw(10) << "messages" << std::setw(11)
      << "rate Hz" << std::setw(11) << "span s" << std::setw(11) << "kB/s" << std::setw(9) << "dropped" << std::setw(7)
      << "gaps"
      << "  schema\n";
  for (const lg::ChannelInfo& c : info.channels) {
    const double span_s = spanSeconds(c.first_ns, c.last_ns);
    out << std::left << std::setw(18) << c.topic << std::right << std::setw(10) << c.messages << std::setw(11)
        << c.rate_hz << std::setw(11) << span_s << std::setw(11)
        << (span_s > 0 ? static_cast<double>(c.record_bytes) / span_s / 1e3 : 0.0) << std::setw(9)
        << (c.dropped ? std::to_string(*c.dropped) : std::string("-")) << std::setw(7) << c.gap_count << "  "
        << c.schema_name << "\n";
    for (const lg::TimeGap& g : c.gaps)
      out << "    gap after " << exactSeconds(g.start_ns) << " s: " << std::setprecision(3) << g.length_s
          << " s without a message\n"
          << std::setprecision(2);
    if (c.gap_count > c.gaps.size()) out << "    ... " << c.gap_count - c.gaps.size() << " more gaps\n";
  }
  out << "(kB/s: uncompressed message records; gaps: intervals over the gap factor times the median)\n";
}

// ---- export ----

const lg::Channel& findChannel(const lg::McapReader& reader, const std::string& name) {
  const std::string topic = name.starts_with('/') ? name : "/" + name;
  if (const lg::Channel* c = reader.channelByTopic(topic)) return *c;
  std::string known;
  for (const auto& [id, c] : reader.channels()) known += (known.empty() ? "" : ", ") + c.topic;
  throw CommandFailure(reader.path().string() + ": no channel '" + topic + "' (channels: " + known + ")");
}

registration::PointCloud scanCloud(const hal::LidarScan& scan, std::size_t& dropped) {
  registration::PointCloud cloud;
  cloud.reserve(scan.points.size());
  for (const hal::LidarPoint& p : scan.points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      ++dropped;
      continue;
    }
    cloud.positions.emplace_back(p.x, p.y, p.z);
    cloud.intensities.push_back(p.intensity);
    cloud.rings.push_back(p.ring);
    cloud.times.push_back(p.time_offset_s);
  }
  return cloud;
}

// Every pixel with a depth return, back-projected into the camera's optical
// frame (z forward); intensity is the pixel's grey level.
registration::PointCloud depthCloud(const hal::RgbdFrame& frame) {
  registration::PointCloud cloud;
  const auto& k = frame.intrinsics;
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const auto pixel = static_cast<std::size_t>(v) * static_cast<std::size_t>(k.width) + static_cast<std::size_t>(u);
      if (frame.depth[pixel] == 0) continue;
      const double z = frame.depth[pixel] * k.depth_scale_m;
      cloud.positions.emplace_back(static_cast<float>((u - k.cx) * z / k.fx), static_cast<float>((v - k.cy) * z / k.fy),
                                   static_cast<float>(z));
      const std::uint8_t* rgb = &frame.rgb[3 * pixel];
      cloud.intensities.push_back((static_cast<float>(rgb[0]) + rgb[1] + rgb[2]) / 3.f);
    }
  return cloud;
}

struct CloudExport {
  fs::path folder;
  registration::CloudFormat format = registration::CloudFormat::PlyBinary;
  std::string extension = ".ply";
  std::size_t max_clouds = 0;  // 0: all
  std::size_t written = 0;
  std::size_t dropped_points = 0;

  bool full() const { return max_clouds > 0 && written >= max_clouds; }
  void write(hal::Time stamp, const registration::PointCloud& cloud) {
    std::string index = std::to_string(written);
    index.insert(0, index.size() < 6 ? 6 - index.size() : 0, '0');
    const auto ns = static_cast<std::uint64_t>(hal::toNanoseconds(stamp));
    registration::writeCloud(folder / (index + "_" + exactSeconds(ns) + extension), cloud, format);
    ++written;
  }
};

void exportClouds(const lg::McapReader& reader, const lg::Channel& channel, CloudExport& out) {
  const std::string where = reader.path().string() + ": " + channel.topic;
  hal::codec::vlp16::ScanAssembler assembler;
  lg::MessageCursor cursor(reader, {channel.id});
  while (!out.full()) {
    const auto m = cursor.next();
    if (!m) break;
    const hal::Time stamp = hal::timeFromNanoseconds(static_cast<std::int64_t>(m->log_time));
    const hal::SensorMessage message =
        lg::decodeMessage(channel, m->data, stamp, where + " #" + std::to_string(m->sequence));
    if (const auto* scan = std::get_if<hal::LidarScan>(&message)) {
      out.write(scan->stamp, scanCloud(*scan, out.dropped_points));
    } else if (const auto* packet = std::get_if<hal::LidarPacket>(&message)) {
      if (auto assembled = assembler.add(*packet))
        out.write(assembled->stamp, scanCloud(*assembled, out.dropped_points));
    } else if (const auto* frame = std::get_if<hal::RgbdFrame>(&message)) {
      out.write(frame->stamp, depthCloud(*frame));
    }
  }
  if (assembler.decodeErrors() > 0)
    std::cerr << "log export: " << assembler.decodeErrors()
              << " undecodable packets skipped (last: " << assembler.lastError() << ")\n";
}

bool isCloudChannel(const lg::Channel& channel) {
  const auto kind = lg::sensorKindOf(channel);
  if (!kind) return false;
  const std::size_t scan = hal::SensorMessage(hal::LidarScan{}).index();
  const std::size_t packet = hal::SensorMessage(hal::LidarPacket{}).index();
  const std::size_t frame = hal::SensorMessage(hal::RgbdFrame{}).index();
  return *kind == scan || *kind == packet || *kind == frame;
}

struct ExportArgs {
  std::string file, channel, out, format = "ply";
  std::size_t max_clouds = 0;
};

void runExport(const ExportArgs& args) {
  const lg::McapReader reader(args.file);
  const lg::Channel& channel = findChannel(reader, args.channel);
  if (channel.message_encoding == lg::kJsonEncoding) {
    if (args.out.empty() || args.out == "-") {
      lg::writeChannelCsv(reader, channel, std::cout);
      if (!std::cout.flush()) throw CommandFailure("log export: writing to standard output failed (disk full?)");
      return;
    }
    std::ofstream file(args.out);
    if (!file) throw CommandFailure("log export: cannot write " + args.out);
    const auto rows = lg::writeChannelCsv(reader, channel, file);
    file.close();
    if (!file) {  // a full disk: a cut CSV would pass for a shorter channel
      std::error_code ec;
      if (fs::is_regular_file(args.out, ec)) fs::remove(args.out, ec);  // never a device (/dev/full)
      throw CommandFailure("log export: writing " + args.out + " failed (disk full?); an incomplete file is removed");
    }
    std::cout << "log export: " << rows << " rows of " << channel.topic << " to " << args.out << "\n";
    return;
  }
  if (!isCloudChannel(channel))
    throw CommandFailure("log export: " + channel.topic + " (" + channel.message_encoding +
                         ") has neither a CSV nor a cloud form");
  CloudExport out;
  out.folder = args.out.empty() ? fs::path(fs::path(args.file).stem().string() + "_" + channel.topic.substr(1))
                                : fs::path(args.out);
  out.format = args.format == "pcd" ? registration::CloudFormat::PcdBinary : registration::CloudFormat::PlyBinary;
  out.extension = "." + args.format;
  out.max_clouds = args.max_clouds;
  std::error_code ec;
  fs::create_directories(out.folder, ec);
  if (ec) throw CommandFailure("log export: cannot create " + out.folder.string() + ": " + ec.message());
  exportClouds(reader, channel, out);
  std::cout << "log export: " << out.written << " clouds of " << channel.topic << " to " << out.folder.string() << "/";
  if (out.dropped_points > 0) std::cout << " (" << out.dropped_points << " non-finite points left out)";
  std::cout << "\n";
}

// ---- recover ----

void printRecovery(const lg::RecoveryReport& r, const std::string& in, const std::string& out) {
  for (const lg::CorruptRegion& c : r.corrupt)
    std::cout << "  corrupt: " << c.length << " bytes at offset " << c.offset << ": " << c.reason << "\n";
  if (r.truncated_at) std::cout << "  cut short: the last record, at offset " << *r.truncated_at << ", is incomplete\n";
  if (r.orphan_messages > 0)
    std::cout << "  lost " << r.orphan_messages << " messages whose channel record was in a corrupt region\n";
  std::cout << "log recover: " << in << " (" << r.input_bytes << " bytes" << (r.had_data_end ? "" : ", no data end")
            << "): " << r.chunks << " chunks, " << r.messages << " messages recovered to " << out << "\n";
}

void addInfo(CLI::App& log) {
  struct Args {
    std::string file;
    bool json = false;
    lg::LogInfoOptions options;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = log.add_subcommand("info", "channels, message counts, rates, time span, data volume and gaps of a log");
  cmd->add_option("FILE", args->file, "an MCAP field log")->required()->check(CLI::ExistingFile);
  cmd->add_flag("--json", args->json, "print JSON instead of a table");
  cmd->add_option("--gap-factor", args->options.gap_factor,
                  "a gap: an interval longer than this many median intervals of its channel")
      ->check(kPositive)
      ->capture_default_str();
  cmd->add_option("--min-gap", args->options.min_gap_s, "seconds: shorter intervals are never gaps")
      ->check(kNonNegative)
      ->capture_default_str();
  cmd->callback([args] {
    const lg::LogInfo info = lg::describeLog(lg::McapReader(args->file), args->options);
    if (args->json)
      std::cout << std::setw(2) << infoJson(info) << "\n";
    else
      printInfo(info, std::cout);
  });
}

void addExport(CLI::App& log) {
  auto args = std::make_shared<ExportArgs>();
  auto* cmd = log.add_subcommand("export", "one channel as CSV (JSON channels) or one cloud file per scan/frame");
  cmd->add_option("FILE", args->file, "an MCAP field log")->required()->check(CLI::ExistingFile);
  cmd->add_option("--channel", args->channel, "topic, e.g. /imu or imu (see `log info`)")->required();
  cmd->add_option("-o,--out", args->out,
                  "CSV file (default: stdout) or, for clouds, a folder (default: <log stem>_<topic>)")
      ->check(kOutputPath);
  cmd->add_option("--format", args->format, "cloud file format")
      ->check(CLI::IsMember({"ply", "pcd"}))
      ->capture_default_str();
  cmd->add_option("--max", args->max_clouds, "at most this many clouds; 0: all")->capture_default_str();
  cmd->callback([args] { runExport(*args); });
}

void addRecover(CLI::App& log) {
  struct Args {
    std::string in, out, compression = "zstd";
  };
  auto args = std::make_shared<Args>();
  auto* cmd = log.add_subcommand(
      "recover", "rebuild a complete log from a cut or corrupt one: every chunk whose CRC holds is kept");
  cmd->add_option("IN", args->in, "the damaged log")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--out", args->out, "the rebuilt log")
      ->check(kOutputPath)->required();
  cmd->add_option("--compression", args->compression, "chunk compression of the output")
      ->check(CLI::IsMember({"zstd", "lz4", "none"}))
      ->capture_default_str();
  cmd->callback([args] {
    if (fs::exists(args->out) && fs::equivalent(args->in, args->out))
      throw CommandFailure("log recover: the output must not be the input");
    lg::McapWriterOptions options;
    options.compression = lg::compressionFromName(args->compression);
    const lg::RecoveryReport report = lg::recoverLog(args->in, args->out, options);
    printRecovery(report, args->in, args->out);
    if (report.messages == 0) {  // an empty log is no recovery: leave no file that looks like one
      std::error_code ec;
      if (fs::is_regular_file(args->out, ec)) fs::remove(args->out, ec);
      throw CommandFailure("log recover: nothing recovered from " + args->in + " (no complete chunk or message); " +
                           args->out + " not written");
    }
  });
}

}  // namespace

void addLogCommand(CLI::App& app) {
  auto* log = app.add_subcommand("log", "field logs (MCAP): info, export, recover");
  log->require_subcommand(1);
  addInfo(*log);
  addExport(*log);
  addRecover(*log);
}

}  // namespace tslam::app::cli
