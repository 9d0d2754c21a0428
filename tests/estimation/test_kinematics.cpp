#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "tslam/estimation/kinematics.hpp"

using namespace tslam;
using namespace tslam::estimation;
using Catch::Contains;

namespace {

KinematicsConfig platformGeometry(Platform platform) {
  KinematicsConfig c;
  c.platform = platform;
  c.wheel_radius_m = 0.1;
  c.track_width_m = 0.4;
  c.wheelbase_m = 0.5;
  c.ticks_per_revolution = 1000;
  return c;
}

hal::EncoderTicks ticks(double t_s, std::initializer_list<std::int64_t> counts) {
  hal::EncoderTicks m;
  m.stamp = hal::timeFromSeconds(t_s);
  m.wheel_count = static_cast<std::uint8_t>(counts.size());
  std::size_t i = 0;
  for (auto c : counts) m.position_ticks[i++] = c;
  return m;
}

// 2 pi 0.1 m / 1000 ticks, over a 0.1 s interval: m/s per tick.
const double kSpeedPerTick = 2.0 * std::numbers::pi * 0.1 / 1000.0 / 0.1;

}  // namespace

TEST_CASE("mecanum: ticks of a combined forward, sideways and turning motion") {
  WheelOdometry odo(platformGeometry(Platform::mecanum));
  REQUIRE_FALSE(odo.update(ticks(1.0, {0, 0, 0, 0})).velocity);  // first: reference only
  // fl, fr, rl, rr = 100, 300, 200, 200 ticks in 0.1 s:
  // vx = 800/4, vy = (-100+300+200-200)/4 = 50, wz = (-100+300-200+200)/(4 * 0.45)
  const auto r = odo.update(ticks(1.1, {100, 300, 200, 200}));
  REQUIRE(r.velocity);
  CHECK(r.velocity->v_robot.x() == Approx(200 * kSpeedPerTick));
  CHECK(r.velocity->v_robot.y() == Approx(50 * kSpeedPerTick));
  CHECK(r.velocity->v_robot.z() == 0.0);
  CHECK(r.velocity->yaw_rate_rad_s == Approx(200 / (4 * 0.45) * kSpeedPerTick));
  CHECK(r.velocity->slip_residual_m_s == Approx(0.0).margin(1e-12));
  CHECK_FALSE(r.velocity->slipping);
  CHECK(r.velocity->interval == hal::fromSeconds(0.1));
}

TEST_CASE("mecanum: inverse and forward kinematics are each other's inverse") {
  const auto c = platformGeometry(Platform::mecanum);
  const Eigen::Vector4d u = mecanumInverse(c, 0.7, -0.3, 0.25);
  const PlanarTwist t = mecanumForward(c, u);
  CHECK(t.vx == Approx(0.7));
  CHECK(t.vy == Approx(-0.3));
  CHECK(t.wz == Approx(0.25));
  CHECK(t.slip_residual_m_s == Approx(0.0).margin(1e-12));
}

TEST_CASE("mecanum: one wheel spinning faster is slip, and raises the covariance") {
  WheelOdometry consistent(platformGeometry(Platform::mecanum)), slipping(platformGeometry(Platform::mecanum));
  consistent.update(ticks(0.0, {0, 0, 0, 0}));
  slipping.update(ticks(0.0, {0, 0, 0, 0}));
  const auto ok = consistent.update(ticks(0.1, {200, 200, 200, 200}));
  const auto slip = slipping.update(ticks(0.1, {240, 200, 200, 200}));  // front-left +20 %
  REQUIRE(ok.velocity);
  REQUIRE(slip.velocity);
  CHECK_FALSE(ok.velocity->slipping);
  CHECK(slip.velocity->slipping);
  CHECK(slip.velocity->slip_residual_m_s == Approx(10 * kSpeedPerTick));  // 40 / 4 ticks
  CHECK(slip.velocity->covariance(0, 0) > 4 * ok.velocity->covariance(0, 0));
  CHECK(slip.velocity->covariance(5, 5) > 4 * ok.velocity->covariance(5, 5));
}

TEST_CASE("a slipping wheel's extra turn is taken out of the forward speed, whichever wheel it is") {
  for (const Platform platform : {Platform::mecanum, Platform::differential}) {
    for (std::size_t wheel = 0; wheel < 4; ++wheel) {
      INFO(toString(platform) << ", wheel " << wheel);
      KinematicsConfig config = platformGeometry(platform);
      std::array<std::int64_t, 4> forward{200, 200, 200, 200}, backward{-200, -200, -200, -200};
      forward[wheel] = 240;  // 20 % over-spin
      backward[wheel] = -240;
      for (const bool correct : {true, false}) {
        config.correct_slip_speed = correct;
        WheelOdometry odo(config);
        odo.update(ticks(0.0, {0, 0, 0, 0}));
        const auto ahead = odo.update(ticks(0.1, {forward[0], forward[1], forward[2], forward[3]}));
        odo.update(ticks(0.2, {0, 0, 0, 0}));  // back to where it started
        const auto reverse = odo.update(ticks(0.3, {backward[0], backward[1], backward[2], backward[3]}));
        REQUIRE(ahead.velocity);
        REQUIRE(reverse.velocity);
        REQUIRE(ahead.velocity->slipping);
        const double uncorrected = 210 * kSpeedPerTick;  // a quarter of the over-spin, either platform
        CHECK(ahead.velocity->v_robot.x() == Approx(correct ? 200 * kSpeedPerTick : uncorrected));
        CHECK(reverse.velocity->v_robot.x() == Approx(correct ? -200 * kSpeedPerTick : -uncorrected));
      }
    }
  }
  // Turning on the spot, wheels turn both ways: which way the slip went is unknown.
  WheelOdometry odo(platformGeometry(Platform::mecanum));
  odo.update(ticks(0.0, {0, 0, 0, 0}));
  const auto turning = odo.update(ticks(0.1, {-240, 200, -200, 200}));
  REQUIRE(turning.velocity);
  CHECK(turning.velocity->slipping);
  CHECK(turning.velocity->v_robot.x() == Approx(-10 * kSpeedPerTick));  // the least-squares solution, untouched
}

TEST_CASE("a slip's yaw-rate sigmas integrate to the heading error it makes, not a tenth of it") {
  // Driving straight at 1 m/s, 100 Hz encoders, the front-left wheel 20 %
  // fast for slip_correlation_s: every measured yaw rate is the slip's error.
  for (const Platform platform : {Platform::mecanum, Platform::differential}) {
    INFO(toString(platform));
    const KinematicsConfig config = platformGeometry(platform);
    WheelOdometry odo(config);
    const double dt = 0.01, ticks_per_interval = 1.0 / kSpeedPerTick / 10.0;  // 1 m/s
    const int intervals = static_cast<int>(std::lround(config.slip_correlation_s / dt));
    double heading_error = 0, heading_variance = 0, fl = 0, other = 0;
    odo.update(ticks(0.0, {0, 0, 0, 0}));
    for (int i = 1; i <= intervals; ++i) {
      fl += 1.2 * ticks_per_interval;
      other += ticks_per_interval;
      const auto r =
          odo.update(ticks(i * dt, {std::llround(fl), std::llround(other), std::llround(other), std::llround(other)}));
      REQUIRE(r.velocity);
      CHECK(r.velocity->slipping);
      heading_error += r.velocity->yaw_rate_rad_s * dt;
      heading_variance += r.velocity->covariance(5, 5) * dt * dt;
    }
    const double heading_sigma = std::sqrt(heading_variance);
    CHECK(std::abs(heading_error) > 0.05);  // ~3-6 deg: the slip did turn the wheels' heading
    CHECK(heading_sigma >= std::abs(heading_error));
    CHECK(heading_sigma <= 1.5 * std::abs(heading_error));
  }
}

TEST_CASE("differential: two wheels give forward speed and yaw rate, no sideways motion") {
  WheelOdometry odo(platformGeometry(Platform::differential));
  odo.update(ticks(0.0, {0, 0}));
  const auto r = odo.update(ticks(0.1, {100, 300}));
  REQUIRE(r.velocity);
  CHECK(r.velocity->v_robot.x() == Approx(200 * kSpeedPerTick));
  CHECK(r.velocity->v_robot.y() == 0.0);
  CHECK(r.velocity->yaw_rate_rad_s == Approx(200 * kSpeedPerTick / 0.4));
  // vy = 0 is a constraint with its own small sigma.
  CHECK(r.velocity->covariance(1, 1) == Approx(0.02 * 0.02));
}

TEST_CASE("differential skid steer: front and rear wheels disagreeing on one side is slip") {
  WheelOdometry odo(platformGeometry(Platform::differential));
  odo.update(ticks(0.0, {0, 0, 0, 0}));
  const auto same = odo.update(ticks(0.1, {100, 300, 100, 300}));
  REQUIRE(same.velocity);
  CHECK(same.velocity->v_robot.x() == Approx(200 * kSpeedPerTick));
  CHECK_FALSE(same.velocity->slipping);
  const auto slip = odo.update(ticks(0.2, {200, 600, 160, 600}));
  REQUIRE(slip.velocity);
  CHECK(slip.velocity->slip_residual_m_s == Approx(20 * kSpeedPerTick));  // front-left 100, rear-left 60 ticks
  CHECK(slip.velocity->slipping);
}

TEST_CASE("encoders: bad messages are rejected with the reason") {
  WheelOdometry odo(platformGeometry(Platform::mecanum));
  CHECK_THAT(odo.update(ticks(0.0, {0, 0})).rejection, Contains("2 wheels") && Contains("needs 4"));
  odo.update(ticks(1.0, {0, 0, 0, 0}));
  const auto zero = odo.update(ticks(1.0, {5, 5, 5, 5}));
  CHECK_FALSE(zero.velocity);
  CHECK_THAT(zero.rejection, Contains("zero-length interval"));
  const auto back = odo.update(ticks(0.5, {5, 5, 5, 5}));
  CHECK_FALSE(back.velocity);
  CHECK_THAT(back.rejection, Contains("backwards"));
  const auto gap = odo.update(ticks(3.0, {5, 5, 5, 5}));
  CHECK_FALSE(gap.velocity);
  CHECK_THAT(gap.rejection, Contains("max_interval_s"));
  // The gap restarted the differencing: the next interval is valid again.
  CHECK(odo.update(ticks(3.1, {105, 105, 105, 105})).velocity->v_robot.x() == Approx(100 * kSpeedPerTick));
}
