// The CDR reader and the ROS 2 message decoders on bytes laid out by hand
// from the CDR rules (test_bag.cpp reads bags the official writer made).
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "tslam/hal/ros2/cdr.hpp"
#include "tslam/hal/ros2/ros2_messages.hpp"

using namespace tslam::hal;
using namespace tslam::hal::ros2;
using Catch::Contains;

namespace {

// Bytes in CDR order: each value aligned to its size from the end of the header.
struct Bytes {
  std::vector<std::uint8_t> b{0x00, 0x01, 0x00, 0x00};  // CDR_LE
  bool big = false;
  template <typename T>
  Bytes& put(T v) {
    while ((b.size() - 4) % sizeof(T) != 0) b.push_back(0xEE);  // padding
    std::uint8_t raw[sizeof(T)];
    std::memcpy(raw, &v, sizeof(T));
    if (big) std::reverse(raw, raw + sizeof(T));
    b.insert(b.end(), raw, raw + sizeof(T));
    return *this;
  }
  Bytes& str(const std::string& s) {
    put<std::uint32_t>(static_cast<std::uint32_t>(s.size() + 1));
    b.insert(b.end(), s.begin(), s.end());
    b.push_back(0);
    return *this;
  }
  Bytes& header(std::int32_t sec, std::uint32_t nsec, const std::string& frame) {
    return put(sec).put(nsec).str(frame);
  }
};

}  // namespace

TEST_CASE("CDR: primitives aligned to their size from the end of the header, strings with their NUL") {
  Bytes m;
  m.put<std::uint8_t>(7).put<double>(2.5).str("ab").put<std::uint16_t>(9).put<std::int64_t>(-3);
  CdrReader r(m.b);
  CHECK(r.read<std::uint8_t>("a") == 7);
  CHECK(r.read<double>("b") == 2.5);  // after 7 bytes of padding
  CHECK(r.offset() == 4 + 16);
  CHECK(r.readString("c") == "ab");
  CHECK(r.read<std::uint16_t>("d") == 9);
  CHECK(r.read<std::int64_t>("e") == -3);
  CHECK(r.remaining() == 0);
}

TEST_CASE("CDR: big-endian encapsulation is read, XCDR2 and short messages are refused by name") {
  Bytes m;
  m.b = {0x00, 0x00, 0x00, 0x00};
  m.big = true;
  m.put<std::uint32_t>(0x01020304).put<float>(1.5f);
  CdrReader r(m.b);
  CHECK_FALSE(r.littleEndian());
  CHECK(r.read<std::uint32_t>("u") == 0x01020304u);
  CHECK(r.read<float>("f") == 1.5f);
  const std::vector<std::uint8_t> xcdr2{0x00, 0x07, 0x00, 0x00, 1, 2, 3, 4};
  CHECK_THROWS_WITH(CdrReader(xcdr2), Contains("not plain CDR"));
  const std::vector<std::uint8_t> tiny{0x00};
  CHECK_THROWS_WITH(CdrReader(tiny), Contains("shorter than its 4-byte header"));
}

TEST_CASE("CDR: a truncated field or an impossible sequence length names the field and offset") {
  Bytes m;
  m.put<std::uint32_t>(1000000);  // a sequence count with 0 bytes behind it
  CdrReader r(m.b);
  CHECK_THROWS_WITH(r.readSequence<float>("ranges"), Contains("'ranges'") && Contains("does not fit"));
  Bytes s;
  s.put<std::uint32_t>(50).b.push_back('x');  // a string of 50 bytes, 1 there
  CdrReader rs(s.b);
  CHECK_THROWS_WITH(rs.readString("header.frame_id"), Contains("'header.frame_id'") && Contains("truncated"));
}

TEST_CASE("decodeLaserScan and its planar cloud: ranges outside [range_min, range_max] and non-finite dropped") {
  Bytes m;
  m.header(12, 500, "laser");
  m.put<float>(-1.5f).put<float>(1.5f).put<float>(0.5f).put<float>(0.001f).put<float>(0.1f);
  m.put<float>(0.1f).put<float>(30.f);
  m.put<std::uint32_t>(5);
  for (const float r : {1.0f, 0.05f, 2.0f, std::numeric_limits<float>::infinity(), 40.0f}) m.put(r);
  m.put<std::uint32_t>(0);
  const LaserScanMsg s = decodeLaserScan(m.b);
  CHECK(s.header.stamp == timeFromNanoseconds(12'000'000'500));
  CHECK(s.header.frame_id == "laser");
  REQUIRE(s.ranges.size() == 5);
  const LidarScan scan = toLidarScan(s);
  REQUIRE(scan.points.size() == 2);
  CHECK(scan.points[0].x == Approx(std::cos(-1.5)).epsilon(1e-6));
  CHECK(scan.points[0].y == Approx(std::sin(-1.5)).epsilon(1e-6));
  CHECK(scan.points[1].x == Approx(2.0 * std::cos(-0.5)).epsilon(1e-6));
  CHECK(scan.points[1].time_offset_s == Approx(0.002f));
}

TEST_CASE("decodeImu and decodeOdometry read the fields in ROS 2 order") {
  Bytes imu;
  imu.header(1, 2, "imu_link");
  for (const double v : {0.0, 0.0, 0.0, 1.0}) imu.put(v);
  for (int i = 0; i < 9; ++i) imu.put(0.0);
  for (const double v : {0.1, 0.2, 0.3}) imu.put(v);
  for (int i = 0; i < 9; ++i) imu.put(0.0);
  for (const double v : {0.0, 0.0, 9.8}) imu.put(v);
  for (int i = 0; i < 9; ++i) imu.put(0.0);
  const ImuMsg i = decodeImu(imu.b);
  CHECK(i.sample.stamp == timeFromNanoseconds(1'000'000'002));
  CHECK(i.sample.angular_velocity_rad_s.isApprox(Eigen::Vector3d(0.1, 0.2, 0.3)));
  CHECK(i.sample.linear_acceleration_m_s2.z() == 9.8);

  Bytes odom;
  odom.header(3, 0, "odom").str("base_link");
  for (const double v : {1.0, 2.0, 0.0}) odom.put(v);
  const double s = std::sin(0.25), c = std::cos(0.25);  // yaw 0.5 rad
  for (const double v : {0.0, 0.0, s, c}) odom.put(v);
  for (int k = 0; k < 36; ++k) odom.put(0.0);
  for (const double v : {0.5, 0.0, 0.0, 0.0, 0.0, 0.1}) odom.put(v);
  for (int k = 0; k < 36; ++k) odom.put(0.0);
  const OdometryMsg o = decodeOdometry(odom.b);
  CHECK(o.child_frame_id == "base_link");
  CHECK(o.pose.T_odom_robot.translation().isApprox(Eigen::Vector3d(1, 2, 0)));
  CHECK(Eigen::AngleAxisd(o.pose.T_odom_robot.linear()).angle() == Approx(0.5));
  CHECK(o.pose.linear_velocity_m_s.x() == 0.5);
  CHECK(o.pose.angular_velocity_rad_s.z() == 0.1);
  CHECK(o.pose.velocity_known);
  odom.b.resize(odom.b.size() - 8);
  CHECK_THROWS_WITH(decodeOdometry(odom.b), Contains("'twist.covariance'"));
}

TEST_CASE("PointCloud2: float64 xyz, padding, integer ns times before the stamp, big-endian data") {
  PointCloud2 c;
  c.header.stamp = timeFromNanoseconds(5'000'000'000);
  c.width = 2;
  c.height = 1;
  c.point_step = 32;
  c.fields = {{"x", 0, 8, 1}, {"y", 8, 8, 1}, {"z", 16, 8, 1}, {"t", 24, 5, 1}};  // int32 t in ns
  c.data.resize(64);
  const auto put = [&](std::size_t at, auto v) { std::memcpy(c.data.data() + at, &v, sizeof v); };
  put(0, 1.0), put(8, 2.0), put(16, 3.0), put(24, std::int32_t{-100'000'000});
  put(32, 4.0), put(40, 5.0), put(48, 6.0), put(56, std::int32_t{0});
  const CloudConversion out = toLidarScan(c);
  REQUIRE(out.scan.points.size() == 2);
  CHECK(out.has_point_time);
  CHECK(out.scan.points[1].z == 6.0f);
  // The first point was 0.1 s before the stamp: the scan starts there.
  CHECK(out.scan.stamp == timeFromNanoseconds(4'900'000'000));
  CHECK(out.scan.points[0].time_offset_s == 0.0f);
  CHECK(out.scan.points[1].time_offset_s == Approx(0.1f));

  c.is_bigendian = true;
  for (std::size_t p = 0; p < 2; ++p) {
    for (std::size_t f = 0; f < 3; ++f) std::reverse(c.data.begin() + 32 * p + 8 * f, c.data.begin() + 32 * p + 8 * f + 8);
    std::reverse(c.data.begin() + 32 * p + 24, c.data.begin() + 32 * p + 28);
  }
  CHECK(toLidarScan(c).scan.points[1].y == 5.0f);

  c.fields.pop_back();
  c.fields[2].offset = 30;  // z past the point's end
  CHECK_THROWS_WITH(toLidarScan(c), Contains("'z'") && Contains("outside the point_step"));
  c.fields[2] = PointField{std::string("w"), 16, 8, 1};
  CHECK_THROWS_WITH(toLidarScan(c), Contains("no 'z' field") && Contains("x, y, w"));
  c.fields[2] = {"z", 16, 8, 1};
  c.data.resize(40);
  CHECK_THROWS_WITH(toLidarScan(c), Contains("needs 64 data bytes, has 40"));
}
