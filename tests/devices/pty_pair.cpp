#include "pty_pair.hpp"

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <unistd.h>

#include <cerrno>
#include <stdexcept>

namespace tslam::test {

PtyPair::PtyPair() {
  master_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (master_ < 0 || ::grantpt(master_) != 0 || ::unlockpt(master_) != 0)
    throw std::runtime_error("cannot allocate a pseudo-terminal");
  char name[128];
  if (::ptsname_r(master_, name, sizeof name) != 0) throw std::runtime_error("ptsname_r failed");
  slave_path_ = name;
  ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);
}

PtyPair::~PtyPair() { close(); }

void PtyPair::close() {
  if (master_ >= 0) ::close(master_);
  master_ = -1;
}

void PtyPair::write(std::span<const std::uint8_t> bytes) {
  std::size_t done = 0;
  while (master_ >= 0 && done < bytes.size()) {
    const ssize_t n = ::write(master_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
    } else if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
      pollfd p{master_, POLLOUT, 0};
      ::poll(&p, 1, 50);
    } else {
      throw std::runtime_error("pty write failed");
    }
  }
}

void PtyPair::write(const std::string& text) {
  write(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
}

std::vector<std::uint8_t> PtyPair::read(int timeout_ms) {
  std::vector<std::uint8_t> out;
  pollfd p{master_, POLLIN, 0};
  if (master_ < 0 || ::poll(&p, 1, timeout_ms) <= 0) return out;
  std::uint8_t buffer[1024];
  for (;;) {
    const ssize_t n = ::read(master_, buffer, sizeof buffer);
    if (n <= 0) break;
    out.insert(out.end(), buffer, buffer + n);
  }
  return out;
}

void pointSymlink(const std::filesystem::path& link, const std::string& target) {
  const std::filesystem::path staging = link.string() + ".new";
  std::filesystem::remove(staging);
  std::filesystem::create_symlink(target, staging);
  std::filesystem::rename(staging, link);
}

}  // namespace tslam::test
