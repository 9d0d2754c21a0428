#pragma once
// The simulator as the source of real device bytes: its decoded messages
// turned back into the wire format the real device sends (encoder TPDO1
// frames, Xsens MTData2 messages; LIDAR packets come out of it as bytes).
#include <cstdint>
#include <vector>

#include "tslam/hal/codec/wheel_can.hpp"
#include "tslam/hal/codec/xsens_mt.hpp"
#include "tslam/hal/messages.hpp"
#include "tslam/hal/sim/simulator.hpp"

namespace tslam::test {

// A small ring world, only the named streams enabled.
inline hal::sim::SimConfig smallSim(double duration_s, bool encoders, bool imu, bool lidar) {
  hal::sim::SimConfig c;
  c.ring.circumference_m = 600;
  c.ring.straight_length_m = 20;
  c.ring.door_spacing_m = 150;
  c.ring.monitor_spacing_m = 40;
  c.ring.gallery_count = 1;
  c.ring.wide_area_count = 1;
  c.ring.featureless_stretch_count = 1;
  c.ring.featureless_stretch_length_m = 60;
  c.ring.texture_poor_stretch_count = 1;
  c.ring.texture_poor_stretch_length_m = 40;
  c.duration_s = duration_s;
  c.encoders.enabled = encoders;
  c.imu.enabled = imu;
  c.lidar.enabled = lidar;
  c.lidar.output = "packets";
  c.camera.enabled = false;
  c.radiation.enabled = false;
  return c;
}

// The drives' TPDO1 frames of one encoder sample (the 32-bit counter wraps as on the drive).
inline std::vector<hal::codec::CanFrame> encoderFrames(const hal::EncoderTicks& ticks, int node_base) {
  std::vector<hal::codec::CanFrame> frames;
  for (std::size_t w = 0; w < ticks.wheel_count; ++w) {
    hal::codec::WheelPdo pdo;
    pdo.node_id = static_cast<std::uint8_t>(node_base + static_cast<int>(w));
    pdo.position_ticks = static_cast<std::int32_t>(static_cast<std::uint32_t>(ticks.position_ticks[w]));
    frames.push_back(hal::codec::encodeWheelPdo(pdo));
  }
  return frames;
}

// The Xsens message of one IMU sample (SampleTimeFine from its stamp).
inline std::vector<std::uint8_t> imuBytes(const hal::ImuSample& s, std::uint16_t counter) {
  namespace xs = hal::codec::xsens;
  xs::MtData2Sample sample;
  sample.packet_counter = counter;
  sample.sample_time_fine =
      static_cast<std::uint32_t>(std::llround(hal::toSeconds(s.stamp) * xs::kSampleTimeFineHz) & 0xFFFFFFFF);
  sample.acceleration_m_s2 = s.linear_acceleration_m_s2.cast<float>();
  sample.rate_of_turn_rad_s = s.angular_velocity_rad_s.cast<float>();
  return xs::encodeMessage(xs::encodeMtData2(sample));
}

}  // namespace tslam::test
