#include "tslam/hal/devices/unique_fd.hpp"

#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

namespace tslam::hal::devices {

void UniqueFd::reset() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

WaitResult waitReadable(int fd, Duration timeout) noexcept {
  const Time deadline = SensorClock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - SensorClock::now());
    pollfd p{fd, POLLIN, 0};
    const int n = ::poll(&p, 1, static_cast<int>(std::max<std::int64_t>(0, left.count())));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return WaitResult::error;
    if (n == 0) return WaitResult::timeout;
    if (p.revents & POLLIN) return WaitResult::readable;
    if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) return WaitResult::hangup;
    return WaitResult::timeout;
  }
}

std::string errnoText(int error) {
  char buffer[256];
  // GNU strerror_r returns the message (not always in buffer).
  return ::strerror_r(error, buffer, sizeof buffer);
}

}  // namespace tslam::hal::devices
