#include "tslam/hal/log/recorder.hpp"

#include <sys/statvfs.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>

namespace tslam::hal::log {

namespace {

struct PayloadSize {
  std::size_t operator()(const LidarScan& m) const { return m.points.size() * sizeof(LidarPoint); }
  std::size_t operator()(const LidarPacket& m) const { return m.bytes.size(); }
  std::size_t operator()(const RgbdFrame& m) const { return m.rgb.size() + 2 * m.depth.size(); }
  template <class Small>
  std::size_t operator()(const Small&) const {
    return 0;
  }
};

std::size_t approximateBytes(const SensorMessage& message) {
  return sizeof(SensorMessage) + std::visit(PayloadSize{}, message);
}

std::filesystem::path rotatedPath(const std::filesystem::path& base, std::size_t index) {
  if (index == 0) return base;
  std::string digits = std::to_string(index);
  if (digits.size() < 3) digits.insert(0, 3 - digits.size(), '0');
  return base.parent_path() / (base.stem().string() + "_" + digits + base.extension().string());
}

double freeSpaceMb(const std::filesystem::path& file) {
  struct statvfs fs {};
  const std::filesystem::path dir = file.parent_path().empty() ? "." : file.parent_path();
  if (::statvfs(dir.c_str(), &fs) != 0) return -1.0;  // unknown: do not stop
  return static_cast<double>(fs.f_bavail) * static_cast<double>(fs.f_frsize) / (1024.0 * 1024.0);
}

}  // namespace

Recorder::Recorder(std::filesystem::path path, RecorderConfig config) : base_path_(std::move(path)), config_(config) {
  for (std::size_t i = 0; i < kSensorKinds; ++i) specs_.push_back(sensorChannelSpec(i));
  next_sequence_.assign(specs_.size(), 0);
  for (const ChannelSpec& s : specs_) stats_.channels.push_back({s.topic, 0, 0});
  openFile();
  checkFreeSpace();
  thread_ = std::thread([this] { run(); });
}

Recorder::~Recorder() { close(); }

Recorder::ChannelHandle Recorder::addChannel(ChannelSpec spec) {
  std::lock_guard lock(mutex_);
  stats_.channels.push_back({spec.topic, 0, 0});
  specs_.push_back(std::move(spec));
  next_sequence_.push_back(0);
  return specs_.size() - 1;
}

bool Recorder::record(SensorMessage message) {
  const ChannelHandle channel = message.index();
  const Time stamp = stampOf(message);
  const std::size_t bytes = approximateBytes(message);
  return enqueue(channel, stamp, std::move(message), bytes);
}

void Recorder::addMetadata(Metadata metadata) {
  std::lock_guard lock(mutex_);
  metadata_.push_back(std::move(metadata));
}

bool Recorder::record(ChannelHandle channel, Time stamp, std::string json) {
  const std::size_t bytes = json.size() + sizeof(Item);
  return enqueue(channel, stamp, std::move(json), bytes);
}

bool Recorder::enqueue(ChannelHandle channel, Time stamp, std::variant<SensorMessage, std::string> payload,
                       std::size_t bytes) {
  std::unique_lock lock(mutex_);
  if (channel >= specs_.size()) return false;
  const auto full_now = [&] {
    return queue_.size() >= config_.queue_max_messages || queued_bytes_ + bytes > config_.queue_max_bytes;
  };
  if (config_.wait_when_full)
    room_.wait(lock, [&] { return !full_now() || queue_.empty() || closing_ || stats_.stopped; });
  const std::uint32_t sequence = next_sequence_[channel]++;  // a drop leaves a gap in the file
  const bool full = full_now() && !(config_.wait_when_full && queue_.empty());
  if (full || closing_ || stats_.stopped || toNanoseconds(stamp) < 0) {
    ++stats_.channels[channel].dropped;
    ++stats_.dropped;
    return false;
  }
  queue_.push_back({channel, sequence, static_cast<std::uint64_t>(toNanoseconds(stamp)), std::move(payload), bytes});
  queued_bytes_ += bytes;
  stats_.queue_high_water = std::max(stats_.queue_high_water, queue_.size());
  lock.unlock();
  wake_.notify_one();
  return true;
}

void Recorder::run() {
  using Clock = std::chrono::steady_clock;
  const auto interval = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(config_.flush_interval_s > 0 ? config_.flush_interval_s : 1.0));
  auto next_sync = Clock::now() + interval;
  std::deque<Item> batch;
  for (;;) {
    bool closing = false;
    {
      std::unique_lock lock(mutex_);
      wake_.wait_until(lock, next_sync, [&] { return !queue_.empty() || closing_; });
      batch.swap(queue_);
      queued_bytes_ = 0;
      closing = closing_;
    }
    room_.notify_all();
    for (const Item& item : batch) writeItem(item);
    batch.clear();
    if (Clock::now() >= next_sync) {
      try {
        if (writer_) writer_->sync();
      } catch (const LogError& e) {
        stop(std::string("recording stopped: ") + e.what());
      }
      checkFreeSpace();
      next_sync = Clock::now() + interval;
    }
    if (closing) {
      std::lock_guard lock(mutex_);
      if (queue_.empty()) break;
    }
  }
  closeFile();
}

void Recorder::writeItem(const Item& item) {
  bool stopped = false;
  {
    std::lock_guard lock(mutex_);
    stopped = stats_.stopped;
  }
  if (stopped || !writer_) {
    std::lock_guard lock(mutex_);
    ++stats_.channels[item.channel].dropped;
    ++stats_.dropped;
    return;
  }
  std::uint64_t accepted_before = UINT64_MAX;  // the writer's message count before this message
  try {
    rotateIfDue(item.stamp_ns);
    writePendingMetadata();
    if (item.channel >= file_channel_ids_.size()) file_channel_ids_.resize(item.channel + 1, 0);
    if (file_channel_ids_[item.channel] == 0) {
      ChannelSpec spec;
      {
        std::lock_guard lock(mutex_);
        spec = specs_[item.channel];
      }
      const std::uint16_t schema_id = writer_->addSchema(spec.schema);
      file_channel_ids_[item.channel] =
          writer_->addChannel(Channel{0, schema_id, spec.topic, spec.message_encoding, {}});
    }
    Message m{file_channel_ids_[item.channel], item.sequence, item.stamp_ns, item.stamp_ns, {}};
    if (const auto* sensor = std::get_if<SensorMessage>(&item.payload))
      m.data = encodeMessage(*sensor);
    else
      m.data.assign(std::get<std::string>(item.payload).begin(), std::get<std::string>(item.payload).end());
    accepted_before = writer_->statistics().message_count;
    writer_->write(m);
    if (!file_has_messages_) file_first_stamp_ns_ = item.stamp_ns;
    file_has_messages_ = true;
    std::lock_guard lock(mutex_);
    ++stats_.channels[item.channel].written;
    ++stats_.written;
    stats_.bytes = closed_files_bytes_ + writer_->sizeEstimate();
  } catch (const LogError& e) {
    // The writer may hold the message (its chunk failed to reach the file):
    // counted as written here, closing the file moves the lost ones to dropped.
    const bool accepted = writer_ && writer_->statistics().message_count > accepted_before;
    {
      std::lock_guard lock(mutex_);
      ++(accepted ? stats_.channels[item.channel].written : stats_.channels[item.channel].dropped);
      ++(accepted ? stats_.written : stats_.dropped);
    }
    stop(std::string("recording stopped: ") + e.what());
  }
}

void Recorder::rotateIfDue(std::uint64_t stamp_ns) {
  if (!file_has_messages_) return;
  const bool too_big =
      config_.rotate_size_mb > 0 && static_cast<double>(writer_->sizeEstimate()) >= config_.rotate_size_mb * 1048576.0;
  const bool too_long = config_.rotate_duration_s > 0 && stamp_ns > file_first_stamp_ns_ &&
                        static_cast<double>(stamp_ns - file_first_stamp_ns_) >= config_.rotate_duration_s * 1e9;
  if (!too_big && !too_long) return;
  closeFile();
  openFile();
}

void Recorder::writePendingMetadata() {
  std::vector<Metadata> pending;
  {
    std::lock_guard lock(mutex_);
    pending.assign(metadata_.begin() + static_cast<std::ptrdiff_t>(file_metadata_written_), metadata_.end());
    file_metadata_written_ = metadata_.size();
  }
  for (const Metadata& m : pending) writer_->addMetadata(m);
}

void Recorder::openFile() {
  std::size_t index = 0;
  {
    std::lock_guard lock(mutex_);
    index = stats_.files.size();
  }
  const std::filesystem::path path = rotatedPath(base_path_, index);
  McapWriterOptions options;
  options.compression = config_.compression;
  options.zstd_level = config_.zstd_level;
  options.chunk_size_bytes = static_cast<std::size_t>(config_.chunk_size_bytes);
  writer_ = std::make_unique<McapWriter>(path, options);
  file_channel_ids_.clear();
  file_has_messages_ = false;
  file_metadata_written_ = 0;
  std::lock_guard lock(mutex_);
  stats_.files.push_back(path);
}

// Closes the current file with a metadata record of what was dropped so far.
void Recorder::closeFile() {
  if (!writer_) return;
  Metadata counters{"tslam.recorder", {}};
  {
    std::lock_guard lock(mutex_);
    for (const ChannelCounters& c : stats_.channels)
      if (c.written + c.dropped > 0) counters.entries["dropped " + c.topic] = std::to_string(c.dropped);
    if (stats_.stopped) counters.entries["stop_reason"] = stats_.stop_reason;
  }
  try {
    writePendingMetadata();
    writer_->addMetadata(counters);
    writer_->close();
  } catch (const LogError& e) {
    std::lock_guard lock(mutex_);
    if (!stats_.stopped) stats_.stop_reason = std::string("recording stopped: ") + e.what();
    stats_.stopped = true;
    countUnwrittenAsDropped();
  }
  closed_files_bytes_ += writer_->sizeEstimate();
  {
    std::lock_guard lock(mutex_);
    stats_.bytes = closed_files_bytes_;
  }
  writer_.reset();
}

// After a write error: the messages counted as written whose chunk never
// reached the file (the disk filled, the file grew past its limit) were lost.
void Recorder::countUnwrittenAsDropped() {
  for (std::size_t handle = 0; handle < file_channel_ids_.size(); ++handle) {
    const std::uint16_t id = file_channel_ids_[handle];
    if (id == 0) continue;
    const auto& counts = writer_->statistics().channel_message_counts;
    const auto counted = counts.count(id) ? counts.at(id) : 0;
    const std::uint64_t lost = counted - std::min(counted, writer_->messagesOnDisk(id));
    ChannelCounters& c = stats_.channels[handle];
    c.written -= std::min(c.written, lost);
    c.dropped += lost;
    stats_.written -= std::min(stats_.written, lost);
    stats_.dropped += lost;
  }
}

void Recorder::stop(const std::string& reason) {
  {
    std::lock_guard lock(mutex_);
    if (stats_.stopped) return;
    stats_.stopped = true;
    stats_.stop_reason = reason;
  }
  closeFile();
}

void Recorder::checkFreeSpace() {
  if (!writer_ || config_.min_free_space_mb <= 0) return;
  const double free_mb = freeSpaceMb(writer_->path());
  if (free_mb < 0 || free_mb >= config_.min_free_space_mb) return;
  char text[160];
  std::snprintf(text, sizeof text, "%.0f MB free, below log.min_free_space_mb = %.0f MB", free_mb,
                config_.min_free_space_mb);
  stop("recording stopped cleanly: " + writer_->path().parent_path().string() + ": " + text + "; " +
       writer_->path().string() + " is complete");
}

void Recorder::close() {
  {
    std::lock_guard lock(mutex_);
    if (closing_ && !thread_.joinable()) return;
    closing_ = true;
  }
  wake_.notify_one();
  room_.notify_all();
  if (thread_.joinable()) thread_.join();
  closeFile();
}

RecorderStats Recorder::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

}  // namespace tslam::hal::log
