// The `log` section: recording the sensor streams to a field log.
#include "tslam/app/config.hpp"
#include "tslam/hal/log/log_config.hpp"

namespace tslam::app {

void describe(ConfigVisitor& v, hal::log::LogConfig& c) {
  auto& r = c.recorder;
  v.field("enabled", c.enabled, "record every sensor stream to a field log (MCAP) during `tunnelslam run`");
  v.field("folder", c.folder, "folder of the log files; empty: the run's output folder");
  v.field("file_name", c.file_name, "log file name; {time} becomes the UTC start of the recording, 20261213T145000Z");
  v.choice("compression", c.compression, {"zstd", "lz4", "none"}, "chunk compression");
  v.field("zstd_level", r.zstd_level, "zstd level: 1 is fastest (the CPU goes to SLAM), 19 smallest",
          Range::between(1, 19));
  v.field("chunk_size_bytes", r.chunk_size_bytes, "a chunk is closed at this many uncompressed bytes");
  v.field("flush_interval_s", r.flush_interval_s,
          "open chunks are written and synced to disk at least this often: the most a power cut loses",
          Range::positive());
  v.field("queue_max_messages", r.queue_max_messages,
          "messages waiting for the writer thread; beyond, new ones are dropped and counted");
  v.field("queue_max_bytes", r.queue_max_bytes, "bytes waiting for the writer thread; beyond, drops as above");
  v.field("rotate_size_mb", r.rotate_size_mb, "start a new file past this size (MB); 0: never", Range::atLeast(0));
  v.field("rotate_duration_s", r.rotate_duration_s, "start a new file past this span of message time; 0: never",
          Range::atLeast(0));
  v.field("min_free_space_mb", r.min_free_space_mb,
          "stop recording cleanly when the disk has less free space than this (MB); 0: never", Range::atLeast(0));
}

}  // namespace tslam::app
