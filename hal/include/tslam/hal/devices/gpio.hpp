#pragma once
// GPIO: the radiation probe's pulse output and the operator's marker button
// (input lines with edge events) and the status LED (an output line).
// Everything talks to a GpioChip interface; GpiodChip (libgpiod 1.6) is the
// one thin class that calls the library, so the logic above it is tested
// against a mock chip on machines without GPIO hardware.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "tslam/hal/device.hpp"
#include "tslam/hal/messages.hpp"

namespace tslam::hal::devices {

struct GpioWait {
  enum class Status { edge, timeout, error } status = Status::timeout;
  Time stamp{};  // the kernel's event time (CLOCK_MONOTONIC on Linux >= 5.7)
  Edge edge = Edge::rising;
  std::string reason;  // for error
};

class GpioInputLine {
 public:
  virtual ~GpioInputLine() = default;
  virtual GpioWait waitEdge(Duration timeout) = 0;
};

class GpioOutputLine {
 public:
  virtual ~GpioOutputLine() = default;
  virtual void set(bool on) = 0;
};

enum class EdgeRequest { rising, both };

class GpioChip {
 public:
  virtual ~GpioChip() = default;
  virtual std::string name() const = 0;
  // Throw DeviceError naming the chip and line on failure.
  virtual std::unique_ptr<GpioInputLine> requestInput(unsigned line, EdgeRequest edges,
                                                      const std::string& consumer) = 0;
  virtual std::unique_ptr<GpioOutputLine> requestOutput(unsigned line, bool initial, const std::string& consumer) = 0;
};

// libgpiod 1.6: opens "gpiochip0", "/dev/gpiochip0", a label or a number.
// Throws DeviceError (also when tunnelslam was built without libgpiod).
std::unique_ptr<GpioChip> openGpiodChip(const std::string& chip);
bool haveLibgpiod() noexcept;

using Clock = std::function<Time()>;

struct PulseCounterConfig {
  unsigned line = 17;            // the probe's pulse output
  double interval_s = 1.0;       // one reading per interval
  double uSv_h_per_cps = 0.01;   // calibration: dose rate per count per second
  Duration min_pulse_spacing{};  // rising edges closer than this to the previous one are ignored (0: none)
};

// The radiation probe: rising edges counted per interval (aligned to the
// first interval start), delivered as a RadiationReading at the interval's
// end, dose rate = counts / interval * calibration.
class RadiationPulseCounter final : public RadiationProbe {
 public:
  RadiationPulseCounter(GpioChip& chip, PulseCounterConfig config, Clock clock = SensorClock::now);
  std::string name() const override;
  void open() override;
  ReadResult<RadiationReading> read(Duration timeout) override;
  Health health() const override;
  void close() override;

 private:
  RadiationReading closeInterval();

  GpioChip& chip_;
  PulseCounterConfig config_;
  Clock clock_;
  std::unique_ptr<GpioInputLine> input_;
  Time interval_start_{};
  std::optional<Time> last_pulse_;
  std::uint32_t counts_ = 0;
  std::optional<GpioWait> carried_;  // an edge that belongs to the next interval
  std::string error_;
  std::uint64_t messages_ = 0, ignored_ = 0;
  std::optional<Time> last_data_;
};

struct MarkerButtonConfig {
  unsigned line = 27;
  bool active_low = true;  // pressed pulls the line low (pull-up wiring)
  Duration debounce = std::chrono::milliseconds(30);
};

// The operator's marker button: one GpioEdgeEvent (edge = rising) per
// debounced press, stamped at the press.
class MarkerButton final : public Device<GpioEdgeEvent> {
 public:
  MarkerButton(GpioChip& chip, MarkerButtonConfig config) : chip_(chip), config_(config) {}
  std::string name() const override;
  void open() override;
  ReadResult<GpioEdgeEvent> read(Duration timeout) override;
  Health health() const override;
  void close() override { input_.reset(); }

 private:
  GpioChip& chip_;
  MarkerButtonConfig config_;
  std::unique_ptr<GpioInputLine> input_;
  std::optional<Time> last_edge_;
  std::string error_;
  std::uint64_t presses_ = 0, bounces_ = 0;
  std::optional<Time> last_data_;
};

// The status LED: steady on when every device is ok, slow blink (1 Hz) when
// one is stale, fast blink (4 Hz) when one is disconnected.
class StatusLed {
 public:
  StatusLed(GpioChip& chip, unsigned line);
  // Sets the LED for `worst` at time `now`; call a few times per second.
  void show(HealthState worst, Time now);

 private:
  std::unique_ptr<GpioOutputLine> output_;
  std::optional<bool> lit_;
};

}  // namespace tslam::hal::devices
