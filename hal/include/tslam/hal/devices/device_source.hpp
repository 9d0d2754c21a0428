#pragma once
// Live devices merged into one MessageSource: one reader thread per device,
// messages handed out in stamp order. The merge waits at most max_latency
// (wall time) for a quiet stream before passing it over, so a stale or
// unplugged device delays the others by that much and no more; a message
// older than one already handed out (a stream that was passed over) is
// dropped and counted. Health is reported per stream.
#include <atomic>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "tslam/hal/device.hpp"
#include "tslam/hal/source.hpp"

namespace tslam::hal::devices {

// A device of any message type, as the merge sees it.
class DeviceStream {
 public:
  virtual ~DeviceStream() = default;
  virtual const std::string& stream() const = 0;  // "encoders", "imu", "lidar", ...
  virtual void open() = 0;
  virtual ReadResult<SensorMessage> read(Duration timeout) = 0;
  virtual Health health() const = 0;
  virtual void close() = 0;
};

template <class Message>
class TypedDeviceStream final : public DeviceStream {
 public:
  TypedDeviceStream(std::string stream, std::unique_ptr<Device<Message>> device)
      : stream_(std::move(stream)), device_(std::move(device)) {}
  const std::string& stream() const override { return stream_; }
  void open() override { device_->open(); }
  ReadResult<SensorMessage> read(Duration timeout) override {
    ReadResult<Message> r = device_->read(timeout);
    ReadResult<SensorMessage> out{r.status, std::nullopt, std::move(r.reason)};
    if (r.message) out.message = SensorMessage(std::move(*r.message));
    return out;
  }
  Health health() const override { return device_->health(); }
  void close() override { device_->close(); }

 private:
  std::string stream_;
  std::unique_ptr<Device<Message>> device_;
};

template <class Message>
std::unique_ptr<DeviceStream> asStream(std::string stream, std::unique_ptr<Device<Message>> device) {
  return std::make_unique<TypedDeviceStream<Message>>(std::move(stream), std::move(device));
}

struct DeviceSourceConfig {
  Duration max_latency = std::chrono::milliseconds(200);      // longest wait for a quiet stream
  Duration read_timeout = std::chrono::milliseconds(50);      // each reader's poll period
  std::size_t queue_limit = 20000;                            // per stream; the oldest are dropped beyond it
  Duration reopen_interval = std::chrono::milliseconds(500);  // retrying a device that failed to open
};

class DeviceSource final : public MessageSource {
 public:
  // Opens every device (a failure leaves that stream disconnected, with the
  // reason, and its reader retrying the open) and starts reading.
  DeviceSource(std::vector<std::unique_ptr<DeviceStream>> streams, DeviceSourceConfig config = {});
  ~DeviceSource() override;
  DeviceSource(const DeviceSource&) = delete;
  DeviceSource& operator=(const DeviceSource&) = delete;

  // The next message in stamp order; nullopt once every stream has ended or stop() was called.
  std::optional<SensorMessage> next() override;
  std::vector<StreamHealth> health() const override;
  void stop();
  // Stops reading; next() hands out what is already queued, then ends.
  void finish();
  std::uint64_t droppedLate() const;

 private:
  struct Queued {
    SensorMessage message;
    Time stamp;
    std::chrono::steady_clock::time_point arrived;
  };
  struct Lane {
    std::unique_ptr<DeviceStream> device;
    std::deque<Queued> queue;
    Health health;
    bool ended = false;
    std::uint64_t overflow = 0;
    std::thread reader;
  };
  void readLoop(Lane& lane);
  std::optional<std::size_t> ready(std::chrono::steady_clock::time_point now) const;

  DeviceSourceConfig config_;
  std::vector<std::unique_ptr<Lane>> lanes_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> finish_{false};
  std::optional<Time> last_out_;
  std::uint64_t dropped_late_ = 0;
};

}  // namespace tslam::hal::devices
