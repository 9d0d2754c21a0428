#include "tslam/app/sd_notify.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <mutex>

namespace tslam::app::service {

namespace {

std::string environment(const char* name) {
  const char* value = std::getenv(name);
  return value ? value : "";
}

// sockaddr_un for a path or an abstract name ('@' becomes the leading NUL).
std::optional<std::pair<sockaddr_un, socklen_t>> socketAddress(const std::string& path) {
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  if (path.size() >= sizeof(address.sun_path)) return std::nullopt;
  std::memcpy(address.sun_path, path.data(), path.size());
  if (path[0] == '@') address.sun_path[0] = '\0';
  // An abstract name's length is exact (no terminating NUL counts).
  const auto length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + path.size() + (path[0] == '@' ? 0 : 1));
  return std::pair{address, length};
}

}  // namespace

SdNotifier::SdNotifier(std::string socket_path) : socket_path_(std::move(socket_path)) {}

SdNotifier SdNotifier::fromEnvironment() { return SdNotifier(environment("NOTIFY_SOCKET")); }

bool SdNotifier::send(const std::string& state) {
  if (!enabled()) return true;
  const auto address = socketAddress(socket_path_);
  if (!address || (socket_path_[0] != '/' && socket_path_[0] != '@')) {
    last_error_ = "NOTIFY_SOCKET '" + socket_path_ + "' is no absolute path or '@' name that fits a socket address";
    return false;
  }
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    last_error_ = std::string("socket: ") + std::strerror(errno);
    return false;
  }
  // Never blocks: a datagram socket whose reader has fallen behind (the
  // kernel queues net.unix.max_dgram_qlen, 10 here) would otherwise hold the
  // watchdog thread in sendto, and with it a clean stop that joins it. A
  // dropped state is reported; the next ping follows.
  const ssize_t sent = ::sendto(fd, state.data(), state.size(), MSG_NOSIGNAL | MSG_DONTWAIT,
                                reinterpret_cast<const sockaddr*>(&address->first), address->second);
  const int error = errno;
  ::close(fd);
  if (sent != static_cast<ssize_t>(state.size())) {
    last_error_ = "send to " + socket_path_ + ": " +
                  (error == EAGAIN || error == EWOULDBLOCK ? "its queue is full (nobody reads it), the message is dropped"
                                                           : std::strerror(error));
    return false;
  }
  return true;
}

std::optional<std::chrono::microseconds> watchdogPeriodFromEnvironment() {
  const std::string usec = environment("WATCHDOG_USEC");
  const std::string pid = environment("WATCHDOG_PID");
  if (usec.empty()) return std::nullopt;
  if (!pid.empty() && std::strtoll(pid.c_str(), nullptr, 10) != ::getpid()) return std::nullopt;
  char* end = nullptr;
  const long long period = std::strtoll(usec.c_str(), &end, 10);
  if (*end != '\0' || period <= 0) return std::nullopt;
  return std::chrono::microseconds(period);
}

WatchdogPinger::WatchdogPinger(SdNotifier notifier, std::chrono::microseconds period)
    : notifier_(std::move(notifier)), period_(period), thread_([this](std::stop_token token) { run(token); }) {}

WatchdogPinger::~WatchdogPinger() = default;  // the jthread stops and joins

void WatchdogPinger::run(std::stop_token token) {
  std::mutex mutex;
  std::condition_variable_any wake;
  std::uint64_t pinged_at = 0;
  std::unique_lock lock(mutex);
  while (!wake.wait_for(lock, token, period_ / 2, [&token] { return token.stop_requested(); })) {
    const std::uint64_t beats = beats_.load(std::memory_order_relaxed);
    if (beats == pinged_at) continue;  // no progress since the last ping: let the watchdog fire
    pinged_at = beats;
    if (notifier_.watchdog()) pings_.fetch_add(1);
  }
}

}  // namespace tslam::app::service
