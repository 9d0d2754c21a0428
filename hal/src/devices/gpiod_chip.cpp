// The only file that calls libgpiod (v1.6 API). Without libgpiod the chip
// cannot be opened and says why.
#include "tslam/hal/devices/gpio.hpp"

#if TSLAM_HAVE_LIBGPIOD
#include <gpiod.h>

#include <cerrno>
#include <ctime>

#include "tslam/hal/devices/unique_fd.hpp"
#endif

namespace tslam::hal::devices {

#if TSLAM_HAVE_LIBGPIOD

namespace {

using ChipHandle = std::shared_ptr<gpiod_chip>;

std::string describe(const ChipHandle& chip, unsigned line) {
  return std::string("gpio ") + gpiod_chip_name(chip.get()) + " line " + std::to_string(line);
}

gpiod_line* getLine(const ChipHandle& chip, unsigned line) {
  gpiod_line* handle = gpiod_chip_get_line(chip.get(), line);
  if (handle == nullptr) throw DeviceError(describe(chip, line) + ": no such line (" + errnoText(errno) + ")");
  return handle;
}

class GpiodInput final : public GpioInputLine {
 public:
  GpiodInput(ChipHandle chip, gpiod_line* line, std::string who)
      : chip_(std::move(chip)), line_(line), who_(std::move(who)) {}
  ~GpiodInput() override { gpiod_line_release(line_); }
  GpioWait waitEdge(Duration timeout) override {
    GpioWait out;
    const auto ns = std::max<std::int64_t>(0, timeout.count());
    const timespec wait{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
    const int ready = gpiod_line_event_wait(line_, &wait);
    if (ready == 0) return out;
    gpiod_line_event event{};
    if (ready < 0 || gpiod_line_event_read(line_, &event) != 0) {
      out.status = GpioWait::Status::error;
      out.reason = who_ + ": event wait failed (" + errnoText(errno) + ")";
      return out;
    }
    out.status = GpioWait::Status::edge;
    out.edge = event.event_type == GPIOD_LINE_EVENT_RISING_EDGE ? Edge::rising : Edge::falling;
    out.stamp = timeFromNanoseconds(event.ts.tv_sec * 1'000'000'000LL + event.ts.tv_nsec);
    return out;
  }

 private:
  ChipHandle chip_;  // the chip outlives its lines
  gpiod_line* line_;
  std::string who_;
};

class GpiodOutput final : public GpioOutputLine {
 public:
  GpiodOutput(ChipHandle chip, gpiod_line* line) : chip_(std::move(chip)), line_(line) {}
  ~GpiodOutput() override { gpiod_line_release(line_); }
  void set(bool on) override { gpiod_line_set_value(line_, on ? 1 : 0); }

 private:
  ChipHandle chip_;
  gpiod_line* line_;
};

class GpiodChip final : public GpioChip {
 public:
  explicit GpiodChip(ChipHandle chip) : chip_(std::move(chip)) {}
  std::string name() const override { return gpiod_chip_name(chip_.get()); }

  std::unique_ptr<GpioInputLine> requestInput(unsigned line, EdgeRequest edges, const std::string& consumer) override {
    gpiod_line* handle = getLine(chip_, line);
    const int rc = edges == EdgeRequest::rising ? gpiod_line_request_rising_edge_events(handle, consumer.c_str())
                                                : gpiod_line_request_both_edges_events(handle, consumer.c_str());
    if (rc != 0) throw DeviceError(describe(chip_, line) + ": cannot request edge events (" + errnoText(errno) + ")");
    return std::make_unique<GpiodInput>(chip_, handle, describe(chip_, line));
  }

  std::unique_ptr<GpioOutputLine> requestOutput(unsigned line, bool initial, const std::string& consumer) override {
    gpiod_line* handle = getLine(chip_, line);
    if (gpiod_line_request_output(handle, consumer.c_str(), initial ? 1 : 0) != 0)
      throw DeviceError(describe(chip_, line) + ": cannot request as output (" + errnoText(errno) + ")");
    return std::make_unique<GpiodOutput>(chip_, handle);
  }

 private:
  ChipHandle chip_;
};

}  // namespace

std::unique_ptr<GpioChip> openGpiodChip(const std::string& chip) {
  gpiod_chip* handle = gpiod_chip_open_lookup(chip.c_str());
  if (handle == nullptr) throw DeviceError("gpio " + chip + ": cannot open the chip (" + errnoText(errno) + ")");
  return std::make_unique<GpiodChip>(ChipHandle(handle, gpiod_chip_close));
}

bool haveLibgpiod() noexcept { return true; }

#else

std::unique_ptr<GpioChip> openGpiodChip(const std::string& chip) {
  throw DeviceError("gpio " + chip + ": tunnelslam was built without libgpiod (install libgpiod-dev, reconfigure)");
}

bool haveLibgpiod() noexcept { return false; }

#endif

}  // namespace tslam::hal::devices
