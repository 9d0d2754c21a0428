#pragma once
// The systemd service notification protocol (sd_notify(3)), written out
// rather than linked from libsystemd: each state change is one datagram of
// "KEY=VALUE" lines sent to the AF_UNIX socket named by $NOTIFY_SOCKET (a
// leading '@' names a socket in the abstract namespace).
#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <thread>

namespace tslam::app::service {

class SdNotifier {
 public:
  // Disabled (every send is a no-op) when socket_path is empty.
  explicit SdNotifier(std::string socket_path = {});
  // $NOTIFY_SOCKET; disabled when unset (not started by systemd).
  static SdNotifier fromEnvironment();

  bool enabled() const noexcept { return !socket_path_.empty(); }
  const std::string& socketPath() const noexcept { return socket_path_; }
  // Sends `state` ("READY=1", "WATCHDOG=1\nSTATUS=..."). Returns false (and
  // keeps the reason in lastError()) when the datagram could not be sent.
  bool send(const std::string& state);
  bool ready(const std::string& status) { return send("READY=1\nSTATUS=" + status); }
  bool watchdog() { return send("WATCHDOG=1"); }
  bool stopping(const std::string& status) { return send("STOPPING=1\nSTATUS=" + status); }
  const std::string& lastError() const noexcept { return last_error_; }

 private:
  std::string socket_path_;
  std::string last_error_;
};

// The watchdog period systemd asks for: $WATCHDOG_USEC, when $WATCHDOG_PID
// is unset or names this process. nullopt: no watchdog.
std::optional<std::chrono::microseconds> watchdogPeriodFromEnvironment();

// Pings the watchdog (WATCHDOG=1) every period/2, but only when the
// pipeline has made progress (beat()) since the previous ping: a hung
// pipeline stops the pings and systemd restarts the service.
class WatchdogPinger {
 public:
  // Pings through its own copy of `notifier` from a thread of its own.
  WatchdogPinger(SdNotifier notifier, std::chrono::microseconds period);
  ~WatchdogPinger();
  WatchdogPinger(const WatchdogPinger&) = delete;
  WatchdogPinger& operator=(const WatchdogPinger&) = delete;

  // Called by the survey loop for every message it has processed.
  void beat() noexcept { beats_.fetch_add(1, std::memory_order_relaxed); }
  std::uint64_t pings() const noexcept { return pings_.load(); }

 private:
  void run(std::stop_token token);

  SdNotifier notifier_;
  std::chrono::microseconds period_;
  std::atomic<std::uint64_t> beats_{0};
  std::atomic<std::uint64_t> pings_{0};
  std::jthread thread_;
};

}  // namespace tslam::app::service
