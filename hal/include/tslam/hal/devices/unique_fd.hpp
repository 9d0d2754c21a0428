#pragma once
// A POSIX file descriptor owned by one object, and waiting on it with a
// timeout: the plumbing every live backend shares.
#include <string>
#include <utility>

#include "tslam/hal/time.hpp"

namespace tslam::hal::devices {

class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) noexcept : fd_(fd) {}
  ~UniqueFd() { reset(); }
  UniqueFd(UniqueFd&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  UniqueFd& operator=(UniqueFd&& other) noexcept {
    if (this != &other) {
      reset();
      fd_ = std::exchange(other.fd_, -1);
    }
    return *this;
  }
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;

  int get() const noexcept { return fd_; }
  bool valid() const noexcept { return fd_ >= 0; }
  void reset() noexcept;

 private:
  int fd_ = -1;
};

enum class WaitResult { readable, timeout, hangup, error };
// poll()s one descriptor for input; retries on EINTR.
WaitResult waitReadable(int fd, Duration timeout) noexcept;

// strerror of an errno value ("No such file or directory").
std::string errnoText(int error);

}  // namespace tslam::hal::devices
