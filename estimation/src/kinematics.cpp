#include "tslam/estimation/kinematics.hpp"

#include <cmath>
#include <numbers>

namespace tslam::estimation {

namespace {

// Lever of the yaw rate in the mecanum equations: half wheelbase + half track.
double mecanumLever(const KinematicsConfig& c) { return 0.5 * (c.wheelbase_m + c.track_width_m); }

double square(double x) { return x * x; }

}  // namespace

// Rim speeds of the X-configured mecanum wheels (rollers at 45 degrees):
//   u_fl = vx - vy - k wz   u_fr = vx + vy + k wz
//   u_rl = vx + vy - k wz   u_rr = vx - vy + k wz
// The four sign patterns are orthogonal, so the forward solution is a
// projection and (u_fl + u_fr - u_rl - u_rr) / 4 is what no rigid motion explains.
PlanarTwist mecanumForward(const KinematicsConfig& config, const Eigen::Vector4d& u) {
  PlanarTwist t;
  t.vx = (u[0] + u[1] + u[2] + u[3]) / 4.0;
  t.vy = (-u[0] + u[1] + u[2] - u[3]) / 4.0;
  t.wz = (-u[0] + u[1] - u[2] + u[3]) / (4.0 * mecanumLever(config));
  t.slip_residual_m_s = std::abs(u[0] + u[1] - u[2] - u[3]) / 4.0;
  return t;
}

Eigen::Vector4d mecanumInverse(const KinematicsConfig& config, double vx, double vy, double wz) {
  const double kw = mecanumLever(config) * wz;
  return {vx - vy - kw, vx + vy + kw, vx + vy - kw, vx - vy + kw};
}

// Two wheels: left, right. Four (skid steer): each side's mean, the slip
// residual being the larger front/rear disagreement on one side.
PlanarTwist differentialForward(const KinematicsConfig& config, const Eigen::VectorXd& u) {
  double left = u[0], right = u[1], residual = 0.0;
  if (u.size() == 4) {
    left = 0.5 * (u[0] + u[2]);
    right = 0.5 * (u[1] + u[3]);
    residual = 0.5 * std::max(std::abs(u[0] - u[2]), std::abs(u[1] - u[3]));
  }
  PlanarTwist t;
  t.vx = 0.5 * (left + right);
  t.wz = (right - left) / config.track_width_m;
  t.slip_residual_m_s = residual;
  return t;
}

// One wheel running delta fast. Mecanum: all four sign patterns see delta / 4,
// so the residual is delta / 4 and vx, vy, wz are off by residual, residual
// and residual / lever. Skid steer: the residual is delta / 2, the side's mean
// speed is off by delta / 2, so vx by residual / 2 and wz by residual / track.
SlipTwistError slipTwistError(const KinematicsConfig& config, double slip_residual_m_s) {
  if (config.platform == Platform::mecanum) return {slip_residual_m_s, slip_residual_m_s / mecanumLever(config)};
  return {0.5 * slip_residual_m_s, slip_residual_m_s / config.track_width_m};
}

std::string toString(Platform platform) { return platform == Platform::mecanum ? "mecanum" : "differential"; }

WheelOdometry::WheelOdometry(KinematicsConfig config) : config_(config) {}

std::size_t WheelOdometry::expectedWheelCount() const noexcept {
  return config_.platform == Platform::mecanum ? 4 : 0;  // differential: 2 or 4
}

namespace {

// The forward-speed error of one wheel over-spinning, signed as the wheels
// turn; 0 unless all of them turn the same way (otherwise the sign of the
// slipping wheel's error is unknown).
double overSpinSpeedError(const KinematicsConfig& c, double slip_residual_m_s, const Eigen::VectorXd& rim_speeds) {
  const double error = slipTwistError(c, slip_residual_m_s).speed_m_s;
  if ((rim_speeds.array() > 0.0).all()) return error;
  if ((rim_speeds.array() < 0.0).all()) return -error;
  return 0.0;
}

Matrix6d velocityCovariance(const KinematicsConfig& c, const PlanarTwist& t, bool slipping,
                                               double interval_s) {
  const double speed = std::hypot(t.vx, t.vy);
  double sigma_v = c.velocity_sigma_m_s + c.velocity_sigma_per_m_s * speed;
  double sigma_w = c.yaw_rate_sigma_rad_s + c.yaw_rate_sigma_per_rad_s * std::abs(t.wz);
  if (slipping) {
    const SlipTwistError error = slipTwistError(c, t.slip_residual_m_s);
    // A bias e over a slip of T s integrates to e T; white noise of sigma s per
    // interval dt integrates to s sqrt(T dt): equal for s = e sqrt(T / dt).
    const double persistence = std::sqrt(std::max(1.0, c.slip_correlation_s / interval_s));
    sigma_v += c.slip_sigma_gain * error.speed_m_s;
    sigma_w += c.slip_sigma_gain * persistence * error.yaw_rate_rad_s;
  }
  const double sigma_vy = c.platform == Platform::mecanum ? sigma_v : c.constraint_sigma_m_s;
  Matrix6d cov = Matrix6d::Zero();
  cov.diagonal() << square(sigma_v), square(sigma_vy), square(c.constraint_sigma_m_s), square(c.tilt_rate_sigma_rad_s),
      square(c.tilt_rate_sigma_rad_s), square(sigma_w);
  return cov;
}

}  // namespace

WheelOdometryResult WheelOdometry::update(const hal::EncoderTicks& ticks) {
  WheelOdometryResult result;
  const std::size_t n = ticks.wheel_count;
  const bool count_ok = config_.platform == Platform::mecanum ? n == 4 : (n == 2 || n == 4);
  if (!count_ok) {
    result.rejection = "encoders: " + std::to_string(n) + " wheels in the message, the " + toString(config_.platform) +
                       " platform needs " + (config_.platform == Platform::mecanum ? "4" : "2 or 4");
    return result;
  }
  if (previous_ && previous_->wheel_count != ticks.wheel_count) previous_.reset();
  if (!previous_) {
    previous_ = ticks;
    return result;
  }
  const hal::Duration interval = ticks.stamp - previous_->stamp;
  if (interval <= hal::Duration::zero()) {
    result.rejection = interval == hal::Duration::zero()
                           ? "encoders: zero-length interval (same stamp as the previous message)"
                           : "encoders: time went backwards by " + std::to_string(-hal::toSeconds(interval)) + " s";
    return result;
  }
  const double dt = hal::toSeconds(interval);
  if (dt > config_.max_interval_s) {
    result.rejection = "encoders: gap of " + std::to_string(dt) + " s exceeds max_interval_s; differencing restarted";
    previous_ = ticks;
    return result;
  }
  const double metres_per_tick = 2.0 * std::numbers::pi * config_.wheel_radius_m / config_.ticks_per_revolution;
  Eigen::VectorXd rim_speeds(static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i)
    rim_speeds[static_cast<Eigen::Index>(i)] =
        static_cast<double>(ticks.position_ticks[i] - previous_->position_ticks[i]) * metres_per_tick / dt;
  previous_ = ticks;

  const PlanarTwist twist = config_.platform == Platform::mecanum ? mecanumForward(config_, Eigen::Vector4d(rim_speeds))
                                                                  : differentialForward(config_, rim_speeds);
  WheelVelocity v;
  v.stamp = ticks.stamp;
  v.interval = interval;
  v.v_robot = {twist.vx, twist.vy, 0.0};
  v.yaw_rate_rad_s = twist.wz;
  v.slip_residual_m_s = twist.slip_residual_m_s;
  v.slipping = twist.slip_residual_m_s > config_.slip_threshold_m_s;
  v.covariance = velocityCovariance(config_, twist, v.slipping, dt);
  if (v.slipping && config_.correct_slip_speed)
    v.v_robot.x() -= overSpinSpeedError(config_, twist.slip_residual_m_s, rim_speeds);
  result.velocity = v;
  return result;
}

}  // namespace tslam::estimation
