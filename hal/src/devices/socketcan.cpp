#include "tslam/hal/devices/socketcan.hpp"

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>

#include "tslam/hal/device.hpp"

namespace tslam::hal::devices {

namespace {

// A CLOCK_REALTIME stamp (what SO_TIMESTAMP gives) on the monotonic clock.
Time monotonicFromRealtime(const timeval& tv) {
  timespec real{}, mono{};
  ::clock_gettime(CLOCK_REALTIME, &real);
  ::clock_gettime(CLOCK_MONOTONIC, &mono);
  const std::int64_t real_now = real.tv_sec * 1'000'000'000LL + real.tv_nsec;
  const std::int64_t mono_now = mono.tv_sec * 1'000'000'000LL + mono.tv_nsec;
  const std::int64_t stamp_real = tv.tv_sec * 1'000'000'000LL + tv.tv_usec * 1000LL;
  return timeFromNanoseconds(mono_now - (real_now - stamp_real));
}

}  // namespace

void SocketCanBus::open() {
  const std::string who = "socketcan " + config_.interface + ": ";
  UniqueFd fd(::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW));
  if (!fd.valid()) {
    const int error = errno;
    if (error == EAFNOSUPPORT)
      throw DeviceError(who + "this kernel has no CAN support (socket(PF_CAN, SOCK_RAW, CAN_RAW): " + errnoText(error) +
                        "); load the can and can_raw modules, or use the serial-line backend 'slcan'");
    throw DeviceError(who + "cannot create a CAN socket (" + errnoText(error) + ")");
  }
  if (config_.interface.size() >= IFNAMSIZ) throw DeviceError(who + "interface name too long");
  ifreq request{};
  std::strncpy(request.ifr_name, config_.interface.c_str(), IFNAMSIZ - 1);
  if (::ioctl(fd.get(), SIOCGIFINDEX, &request) != 0)
    throw DeviceError(who + "no such interface (" + errnoText(errno) + ")");
  if (!config_.filters.empty()) {
    std::vector<can_filter> filters;
    for (const CanFilter& f : config_.filters) filters.push_back({f.accept, f.mask});
    if (::setsockopt(fd.get(), SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                     static_cast<socklen_t>(filters.size() * sizeof(can_filter))) != 0)
      throw DeviceError(who + "cannot set receive filters (" + errnoText(errno) + ")");
  }
  const int on = 1;
  if (::setsockopt(fd.get(), SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on) != 0)
    throw DeviceError(who + "cannot enable kernel timestamps (" + errnoText(errno) + ")");
  sockaddr_can address{};
  address.can_family = AF_CAN;
  address.can_ifindex = request.ifr_ifindex;
  if (::bind(fd.get(), reinterpret_cast<sockaddr*>(&address), sizeof address) != 0)
    throw DeviceError(who + "cannot bind (" + errnoText(errno) + ")");
  fd_ = std::move(fd);
}

CanRead SocketCanBus::read(Duration timeout) {
  CanRead out;
  const WaitResult waited = fd_.valid() ? waitReadable(fd_.get(), timeout) : WaitResult::error;
  if (waited == WaitResult::timeout) return out;
  can_frame raw{};
  iovec io{&raw, sizeof raw};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timeval))];
  msghdr message{};
  message.msg_iov = &io;
  message.msg_iovlen = 1;
  message.msg_control = control;
  message.msg_controllen = sizeof control;
  const ssize_t n = waited == WaitResult::readable ? ::recvmsg(fd_.get(), &message, MSG_DONTWAIT) : -1;
  if (n != static_cast<ssize_t>(sizeof raw)) {
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) return out;
    out.status = CanRead::Status::disconnected;
    out.reason = "socketcan " + config_.interface + ": " + (n < 0 ? errnoText(errno) : "short frame");
    return out;
  }
  out.status = CanRead::Status::frame;
  out.stamp = SensorClock::now();
  for (cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c))
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_TIMESTAMP) {
      timeval tv{};
      std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
      out.stamp = monotonicFromRealtime(tv);
    }
  out.extended_id = (raw.can_id & CAN_EFF_FLAG) != 0;
  out.remote_request = (raw.can_id & CAN_RTR_FLAG) != 0;
  out.frame.id = raw.can_id & (out.extended_id ? CAN_EFF_MASK : CAN_SFF_MASK);
  out.frame.dlc = std::min<std::uint8_t>(raw.can_dlc, 8);
  std::memcpy(out.frame.data.data(), raw.data, out.frame.dlc);
  return out;
}

bool SocketCanBus::write(const codec::CanFrame& frame, bool extended_id, std::string& reason) {
  can_frame raw{};
  raw.can_id = frame.id | (extended_id ? CAN_EFF_FLAG : 0u);
  raw.can_dlc = frame.dlc;
  std::memcpy(raw.data, frame.data.data(), std::min<std::size_t>(frame.dlc, 8));
  if (fd_.valid() && ::write(fd_.get(), &raw, sizeof raw) == static_cast<ssize_t>(sizeof raw)) return true;
  reason = "socketcan " + config_.interface + ": write failed (" + errnoText(errno) + ")";
  return false;
}

}  // namespace tslam::hal::devices
