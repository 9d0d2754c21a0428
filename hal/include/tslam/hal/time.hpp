#pragma once
// The one time type of tunnelslam: a monotonic clock in integer nanoseconds.
// Every stamped message, every trajectory and every log uses it. The epoch is
// the clock's own (boot time on the robot, the start of the run in the
// simulator); wall-clock time appears only in reports.
#include <chrono>
#include <cstdint>

namespace tslam::hal {

struct SensorClock {
  using rep = std::int64_t;
  using period = std::nano;
  using duration = std::chrono::duration<rep, period>;
  using time_point = std::chrono::time_point<SensorClock>;
  static constexpr bool is_steady = true;
  // Reads CLOCK_MONOTONIC: what live backends stamp messages with.
  static time_point now() noexcept;
};

using Duration = SensorClock::duration;
using Time = SensorClock::time_point;

constexpr double toSeconds(Duration d) noexcept { return std::chrono::duration<double>(d).count(); }
constexpr double toSeconds(Time t) noexcept { return toSeconds(t.time_since_epoch()); }
constexpr Duration fromSeconds(double seconds) noexcept {
  return std::chrono::duration_cast<Duration>(std::chrono::duration<double>(seconds));
}
constexpr Time timeFromSeconds(double seconds) noexcept { return Time{fromSeconds(seconds)}; }
constexpr Time timeFromNanoseconds(std::int64_t ns) noexcept { return Time{Duration{ns}}; }
constexpr std::int64_t toNanoseconds(Time t) noexcept { return t.time_since_epoch().count(); }

// A time as whole seconds (floor, also before the epoch) and nanoseconds
// 0..999999999: ROS's builtin_interfaces/Time and Foxglove's stamp form.
struct SecondsNanoseconds {
  std::int64_t sec = 0;
  std::int64_t nsec = 0;
};
constexpr SecondsNanoseconds splitSeconds(Time t) noexcept {
  const std::int64_t ns = toNanoseconds(t);
  const std::int64_t sec = ns >= 0 ? ns / 1'000'000'000 : -((-ns + 999'999'999) / 1'000'000'000);
  return {sec, ns - sec * 1'000'000'000};
}

}  // namespace tslam::hal
