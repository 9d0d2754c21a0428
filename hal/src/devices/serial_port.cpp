#include "tslam/hal/devices/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>

#include "tslam/hal/device.hpp"

namespace tslam::hal::devices {

namespace {

speed_t toSpeed(int baud) {
  static constexpr std::array<std::pair<int, speed_t>, 15> kRates{{{9600, B9600},
                                                                   {19200, B19200},
                                                                   {38400, B38400},
                                                                   {57600, B57600},
                                                                   {115200, B115200},
                                                                   {230400, B230400},
                                                                   {460800, B460800},
                                                                   {500000, B500000},
                                                                   {576000, B576000},
                                                                   {921600, B921600},
                                                                   {1000000, B1000000},
                                                                   {1500000, B1500000},
                                                                   {2000000, B2000000},
                                                                   {3000000, B3000000},
                                                                   {4000000, B4000000}}};
  for (const auto& [rate, speed] : kRates)
    if (rate == baud) return speed;
  throw DeviceError("serial: " + std::to_string(baud) + " baud is not a standard rate (9600..4000000)");
}

void configureRaw(int fd, int baud, const std::string& path) {
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) throw DeviceError("serial " + path + ": not a terminal (" + errnoText(errno) + ")");
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | CRTSCTS | PARENB);
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;  // reads never block: poll() waits
  tio.c_cc[VTIME] = 0;
  const speed_t speed = toSpeed(baud);
  ::cfsetispeed(&tio, speed);
  ::cfsetospeed(&tio, speed);
  if (::tcsetattr(fd, TCSANOW, &tio) != 0)
    throw DeviceError("serial " + path + ": cannot configure the line (" + errnoText(errno) + ")");
  ::tcflush(fd, TCIFLUSH);  // bytes from before we owned the line
}

}  // namespace

void SerialPort::open(const std::string& path, int baud) {
  close();
  path_ = path;
  UniqueFd fd(::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
  if (!fd.valid()) throw DeviceError("serial " + path + ": cannot open (" + errnoText(errno) + ")");
  configureRaw(fd.get(), baud, path);
  fd_ = std::move(fd);
}

SerialRead SerialPort::read(Duration timeout) {
  SerialRead out;
  if (!fd_.valid()) {
    out.status = SerialRead::Status::disconnected;
    out.reason = "serial " + path_ + ": not open";
    return out;
  }
  const WaitResult waited = waitReadable(fd_.get(), timeout);
  if (waited == WaitResult::timeout) return out;
  std::array<std::uint8_t, 4096> buffer;
  for (;;) {
    const ssize_t n = ::read(fd_.get(), buffer.data(), buffer.size());
    if (n > 0) {
      out.bytes.insert(out.bytes.end(), buffer.begin(), buffer.begin() + n);
      if (static_cast<std::size_t>(n) == buffer.size()) continue;
      break;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK) && waited != WaitResult::hangup) break;
    // 0 bytes after poll said readable, EIO (pty master closed, adapter unplugged), or a hangup.
    if (!out.bytes.empty()) break;  // deliver what came before the hangup first
    out.status = SerialRead::Status::disconnected;
    out.reason = "serial " + path_ + ": device went away (" + (n < 0 ? errnoText(errno) : "hang-up") + ")";
    return out;
  }
  out.status = out.bytes.empty() ? SerialRead::Status::timeout : SerialRead::Status::data;
  return out;
}

bool SerialPort::write(std::span<const std::uint8_t> bytes, std::string& reason) {
  std::size_t done = 0;
  while (fd_.valid() && done < bytes.size()) {
    const ssize_t n = ::write(fd_.get(), bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      pollfd p{fd_.get(), POLLOUT, 0};
      if (::poll(&p, 1, 100) > 0 && !(p.revents & (POLLHUP | POLLERR))) continue;
    }
    reason = "serial " + path_ + ": write failed (" + (n < 0 ? errnoText(errno) : "no progress") + ")";
    return false;
  }
  if (!fd_.valid()) reason = "serial " + path_ + ": not open";
  return fd_.valid();
}

bool SerialPort::write(const std::string& text, std::string& reason) {
  return write(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()), reason);
}

}  // namespace tslam::hal::devices
