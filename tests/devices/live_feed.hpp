#pragma once
// The robot for the live-path tests: the simulator's messages played into
// the real transports at their own times (encoders as slcan lines and the
// IMU as Xsens messages on pseudo-terminals, LIDAR packets over UDP).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <limits>
#include <thread>
#include <vector>

#include "pty_pair.hpp"
#include "sim_feed.hpp"
#include "tslam/hal/devices/slcan.hpp"

namespace tslam::test {

// A UDP port free on loopback a moment ago.
inline int freeUdpPort() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t n = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  ::close(fd);
  return ntohs(a.sin_port);
}

// Plays the messages stamped in [from_s, to_s) into the transports, each at
// start + (its stamp - from_s). Returns the 99th percentile of how late the
// writes were (seconds): a loaded machine cannot feed at the sensors' rate.
inline double driveRobot(const std::vector<hal::SensorMessage>& feed, PtyPair& can, PtyPair& imu, int port,
                         std::chrono::steady_clock::time_point start, double from_s = 0.0,
                         double to_s = std::numeric_limits<double>::infinity()) {
  const int udp = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in lidar{};
  lidar.sin_family = AF_INET;
  lidar.sin_port = htons(static_cast<std::uint16_t>(port));
  lidar.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::uint16_t counter = 0;
  std::vector<double> late_s;
  for (const hal::SensorMessage& m : feed) {
    const double t_s = hal::toSeconds(hal::stampOf(m));
    if (t_s < from_s || t_s >= to_s) continue;
    const auto due = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                 std::chrono::duration<double>(t_s - from_s));
    std::this_thread::sleep_until(due);
    late_s.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - due).count());
    if (const auto* e = std::get_if<hal::EncoderTicks>(&m)) {
      std::string lines;
      for (const auto& f : encoderFrames(*e, 1)) lines += hal::devices::slcan::encodeFrame({f, false, false});
      can.write(lines);
    } else if (const auto* s = std::get_if<hal::ImuSample>(&m)) {
      imu.write(imuBytes(*s, counter++));
    } else if (const auto* p = std::get_if<hal::LidarPacket>(&m)) {
      ::sendto(udp, p->bytes.data(), p->bytes.size(), 0, reinterpret_cast<const sockaddr*>(&lidar), sizeof lidar);
    }
  }
  ::close(udp);
  if (late_s.empty()) return 0.0;
  const auto p99 = late_s.begin() + static_cast<std::ptrdiff_t>(late_s.size() * 99 / 100);
  std::nth_element(late_s.begin(), p99, late_s.end());
  return *p99;
}

}  // namespace tslam::test
