#pragma once
// Records sensor streams (and any JSON channel) to MCAP field logs from any
// number of producer threads. Producers only append to a bounded in-memory
// queue, so a slow disk never blocks a sensor thread; a full queue drops
// the message and counts it (per channel, and as a gap in the channel's
// sequence numbers in the file). One writer thread encodes, compresses and
// writes, syncs at a bounded interval, rotates files by size or duration and
// stops cleanly when free disk space falls below a threshold.
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>
#include <variant>
#include <vector>

#include "tslam/hal/log/mcap_writer.hpp"
#include "tslam/hal/log/message_codec.hpp"

namespace tslam::hal::log {

struct RecorderConfig {
  Compression compression = Compression::zstd;  // chunk compression
  int zstd_level = 1;                           // 1 (fast) .. 19 (small)
  std::uint64_t chunk_size_bytes = 1u << 20;    // uncompressed bytes per chunk
  // Open chunks are closed, written and fdatasync'ed at least this often: the
  // most a power cut can lose.
  double flush_interval_s = 1.0;
  std::uint64_t queue_max_messages = 50000;  // ~30 s of a full suite without camera
  std::uint64_t queue_max_bytes = 256u << 20;
  double rotate_size_mb = 0.0;       // start a new file past this size; 0: never
  double rotate_duration_s = 0.0;    // ... or past this span of message time; 0: never
  double min_free_space_mb = 512.0;  // stop recording (cleanly) below this much free disk
  // An offline producer (the simulator, a replay) that must not lose a
  // message waits for room in the queue instead; sensor threads never do.
  bool wait_when_full = false;
};

struct ChannelCounters {
  std::string topic;
  std::uint64_t written = 0;
  std::uint64_t dropped = 0;  // queue full, recorder stopped, or a stamp before the clock's epoch
};

struct RecorderStats {
  std::uint64_t written = 0;
  std::uint64_t dropped = 0;
  std::uint64_t bytes = 0;  // file bytes, all files
  std::size_t queue_high_water = 0;
  std::vector<ChannelCounters> channels;  // by channel handle
  std::vector<std::filesystem::path> files;
  bool stopped = false;     // by low disk space or a write error
  std::string stop_reason;  // the clear message to show the operator
};

class Recorder {
 public:
  using ChannelHandle = std::size_t;  // 0..kSensorKinds-1 are the sensor streams

  // Opens `path` and starts the writer thread; throws LogError. With
  // rotation, later files are <stem>_001<ext>, <stem>_002<ext>, ...
  Recorder(std::filesystem::path path, RecorderConfig config = {});
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // A JSON channel (poses, health, door events); thread-safe.
  ChannelHandle addChannel(ChannelSpec spec);
  // Never waits for the disk. False: the message was dropped (and counted).
  bool record(SensorMessage message);
  bool record(ChannelHandle channel, Time stamp, std::string json);
  // A metadata record (what is known of the site, the run) written into
  // every file of the recording, near its start; thread-safe.
  void addMetadata(Metadata metadata);

  // Writes what is queued, then the summary; idempotent. Throws nothing:
  // problems end up in stats().stop_reason.
  void close();
  RecorderStats stats() const;

 private:
  struct Item {
    ChannelHandle channel;
    std::uint32_t sequence;
    std::uint64_t stamp_ns;
    std::variant<SensorMessage, std::string> payload;
    std::size_t bytes;
  };
  bool enqueue(ChannelHandle channel, Time stamp, std::variant<SensorMessage, std::string> payload, std::size_t bytes);
  void run();
  void writeItem(const Item& item);
  void openFile();
  void closeFile();
  void countUnwrittenAsDropped();  // with mutex_ held
  void stop(const std::string& reason);
  void checkFreeSpace();
  void rotateIfDue(std::uint64_t stamp_ns);
  void writePendingMetadata();

  std::filesystem::path base_path_;
  RecorderConfig config_;

  mutable std::mutex mutex_;  // guards everything below up to the writer-thread section
  std::condition_variable wake_;
  std::condition_variable room_;  // the writer emptied the queue (wait_when_full)
  std::deque<Item> queue_;
  std::size_t queued_bytes_ = 0;
  bool closing_ = false;
  std::vector<ChannelSpec> specs_;
  std::vector<std::uint32_t> next_sequence_;
  std::vector<Metadata> metadata_;
  RecorderStats stats_;

  // Writer thread only.
  std::unique_ptr<McapWriter> writer_;
  std::vector<std::uint16_t> file_channel_ids_;  // by handle; 0: not yet in this file
  std::uint64_t file_first_stamp_ns_ = 0;
  bool file_has_messages_ = false;
  std::size_t file_metadata_written_ = 0;  // of metadata_
  std::uint64_t closed_files_bytes_ = 0;
  std::thread thread_;
};

}  // namespace tslam::hal::log
