#pragma once
// The `replay` backend: serves a field log's sensor streams in stamp order
// (ties in file order) as a MessageSource, at full speed or paced against
// the wall clock. The same file gives the same messages, bit for bit, every
// run. Channels that are not sensor streams (poses, health) are skipped.
//
// LIDAR logged as raw packets is decoded again, as the live driver does:
// the VLP-16 ScanAssembler turns the packets into full rotations, each
// served at its stamp (its first point) after every message stamped at or
// before it; the last, incomplete rotation is dropped, as live.
#include <deque>
#include <filesystem>
#include <map>

#include "tslam/hal/codec/vlp16.hpp"
#include "tslam/hal/log/mcap_reader.hpp"
#include "tslam/hal/source.hpp"

namespace tslam::hal::log {

struct ReplayConfig {
  bool paced = false;  // false: as fast as the consumer reads
  double speed = 1.0;  // when paced: 2.0 plays twice as fast as recorded
  // A log with LIDAR packets and no scans: serve scans assembled from the
  // packets (not the packets). False: packets as recorded.
  bool packets_to_scans = true;
};

class ReplaySource : public MessageSource {
 public:
  // Throws LogError if the file is not a complete log.
  explicit ReplaySource(const std::filesystem::path& path, ReplayConfig config = {});
  std::optional<SensorMessage> next() override;
  std::vector<StreamHealth> health() const override;
  const McapReader& reader() const noexcept { return reader_; }

 private:
  void pace(Time stamp);
  std::optional<SensorMessage> readDecoded();
  void hold(SensorMessage message);
  bool releasable() const;

  ReplayConfig config_;
  McapReader reader_;
  std::map<std::uint16_t, std::size_t> kind_of_channel_;  // sensor channels only
  MessageCursor cursor_;
  std::map<std::string, Health> health_;
  bool ended_ = false;
  bool assemble_ = false;  // packets_to_scans applies to this log
  codec::vlp16::ScanAssembler assembler_;
  std::deque<SensorMessage> held_;  // read, not yet served: a scan may still go before them
  std::optional<Time> first_stamp_;
  std::chrono::steady_clock::time_point wall_start_;
};

}  // namespace tslam::hal::log
