#include <catch2/catch.hpp>

#include "tslam/hal/messages.hpp"
#include "tslam/hal/time.hpp"

using namespace tslam::hal;

TEST_CASE("time is integer nanoseconds and converts to seconds exactly where representable") {
  const Time t = timeFromSeconds(12.5);
  CHECK(toNanoseconds(t) == 12'500'000'000);
  CHECK(toSeconds(t) == 12.5);
  CHECK(toSeconds(timeFromNanoseconds(1) - Time{}) == Approx(1e-9));
  CHECK(timeFromSeconds(1.0) + fromSeconds(0.25) == timeFromSeconds(1.25));
}

TEST_CASE("the sensor clock is monotonic") {
  const Time a = SensorClock::now();
  const Time b = SensorClock::now();
  CHECK(b >= a);
  static_assert(SensorClock::is_steady);
}

TEST_CASE("an RGB-D frame is valid only when its buffers match its intrinsics") {
  RgbdFrame frame;
  CHECK_FALSE(frame.valid());
  frame.intrinsics.width = 4;
  frame.intrinsics.height = 2;
  frame.rgb.assign(4 * 2 * 3, 0);
  frame.depth.assign(4 * 2, 0);
  CHECK(frame.valid());
  frame.depth.pop_back();
  CHECK_FALSE(frame.valid());
}

TEST_CASE("message defaults are zeroed and stamped at the epoch") {
  const EncoderTicks ticks;
  CHECK(ticks.wheel_count == 0);
  CHECK(ticks.position_ticks[3] == 0);
  const ImuSample imu;
  CHECK(imu.angular_velocity_rad_s.isZero());
  const LandmarkEvent door;
  CHECK(door.T_robot_landmark.isApprox(Eigen::Isometry3d::Identity()));
  CHECK(toNanoseconds(RadiationReading{}.stamp) == 0);
}

#include "tslam/hal/source.hpp"

TEST_CASE("a sensor message knows its stamp and its stream name") {
  ImuSample imu;
  imu.stamp = timeFromSeconds(3.0);
  const SensorMessage m = imu;
  CHECK(stampOf(m) == timeFromSeconds(3.0));
  CHECK(std::string(streamName(m)) == "imu");
  CHECK(std::string(streamName(SensorMessage{LidarScan{}})) == "lidar");
}
