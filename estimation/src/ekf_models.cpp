#include "ekf_models.hpp"

#include <algorithm>

#include "tslam/geometry/rotation.hpp"

namespace tslam::estimation::ekf_detail {

PoseTwist poseTwistOf(const State& s) {
  PoseTwist out;
  out.stamp = s.t;
  out.T_odom_robot.linear() = s.R;
  out.T_odom_robot.translation() = s.p;
  out.v_robot = s.v;
  out.w_robot = s.w;
  return out;
}

FilterModels::FilterModels(EkfConfig c) : config(std::move(c)) {
  const auto& rpy = config.imu_rpy_robot_rad;
  R_robot_imu = rpy.size() == 3 ? geometry::rotationFromRpy(rpy[0], rpy[1], rpy[2]) : Eigen::Matrix3d::Identity();
  T_robot_camera = geometry::poseFromXyzRpy(config.camera_xyz_rpy_robot);
  for (int row = 0; row < 6; ++row)
    if (config.vo_fuse[static_cast<std::size_t>(row)]) vo_fused_rows.push_back(row);
}

// --- motion model ---------------------------------------------------------

// The pose error xi (T_true = T Exp(xi)) is carried through a constant
// twist step exactly by the adjoint of the step's inverse: a heading error
// of tens of degrees stays a Gaussian in xi (the "banana" of dead
// reckoning), where additive odom-frame position errors would not.
void FilterModels::predictStep(State& s, double dt) const {
  Vector6d twist_step;
  twist_step << s.v * dt, s.w * dt;
  const Eigen::Isometry3d step = geometry::expSE3(twist_step);
  MatrixNd F = MatrixNd::Identity();
  F.block<6, 6>(kP, kP) = geometry::adjointSE3(step.inverse());
  F.block<3, 3>(kP, kV) = Eigen::Matrix3d::Identity() * dt;  // right Jacobian of a 5 ms step: identity
  F.block<3, 3>(kTheta, kW) = geometry::rightJacobianSO3(s.w * dt) * dt;
  s.p += s.R * step.translation();
  s.R = s.R * step.linear();
  MatrixNd Q = MatrixNd::Zero();
  const auto& c = config;
  Q.diagonal().segment<3>(kV).setConstant(c.linear_accel_noise_m_s2 * c.linear_accel_noise_m_s2 * dt);
  Q.diagonal().segment<3>(kW).setConstant(c.angular_accel_noise_rad_s2 * c.angular_accel_noise_rad_s2 * dt);
  Q.diagonal().segment<3>(kBg).setConstant(c.gyro_bias_walk_rad_s2 * c.gyro_bias_walk_rad_s2 * dt);
  Q.diagonal().segment<3>(kBa).setConstant(c.accel_bias_walk_m_s3 * c.accel_bias_walk_m_s3 * dt);
  const double driven_m = std::abs(s.v.x()) * dt;  // the VO bias walks with the distance, not the time
  Q.diagonal().segment<3>(kVb).setConstant(c.vo_bias_translation_walk * c.vo_bias_translation_walk * driven_m);
  Q.diagonal().segment<3>(kVb + 3).setConstant(c.vo_bias_rotation_walk_rad_m * c.vo_bias_rotation_walk_rad_m *
                                               driven_m);
  s.P = F * s.P * F.transpose() + Q;
}

void FilterModels::predict(State& s, hal::Time t) const {
  const double total = hal::toSeconds(t - s.t);
  if (total > 0) {
    const int steps = std::max(1, static_cast<int>(std::ceil(total / config.max_predict_step_s)));
    for (int i = 0; i < steps; ++i) predictStep(s, total / steps);
  }
  s.t = std::max(s.t, t);
}

// Wheels measure (vx (1 + cx), vy + cy vx, vz, wx, wy, wz + cw vx).
UpdateResult FilterModels::updateWheel(State& s, const WheelVelocity& m) const {
  const double vx = s.v.x();
  Eigen::Matrix<double, 6, kN> H = Eigen::Matrix<double, 6, kN>::Zero();
  H.block<3, 3>(0, kV).setIdentity();
  H.block<3, 3>(3, kW).setIdentity();
  H(0, kV) = 1.0 + s.c.x();
  H(0, kC) = vx;
  H(1, kV) = s.c.y();
  H(1, kC + 1) = vx;
  H(5, kV) = s.c.z();
  H(5, kC + 2) = vx;
  Vector6d predicted;
  predicted << vx * (1.0 + s.c.x()), s.v.y() + s.c.y() * vx, s.v.z(), s.w.x(), s.w.y(), s.w.z() + s.c.z() * vx;
  Vector6d measured;
  measured << m.v_robot, 0.0, 0.0, m.yaw_rate_rad_s;
  return kalmanUpdate<6>(s, Vector6d(measured - predicted), H, m.covariance, config.wheel.gate_chi2);
}

UpdateResult FilterModels::updateGyro(State& s, const hal::ImuSample& m) const {
  Eigen::Matrix<double, 3, kN> H = Eigen::Matrix<double, 3, kN>::Zero();
  H.block<3, 3>(0, kW).setIdentity();
  H.block<3, 3>(0, kBg).setIdentity();
  const Eigen::Vector3d residual = R_robot_imu * m.angular_velocity_rad_s - (s.w + s.bg);
  const Eigen::Matrix3d noise = Eigen::Matrix3d::Identity() * config.gyro_noise_rad_s * config.gyro_noise_rad_s;
  return kalmanUpdate<3>(s, residual, H, noise, config.gyro.gate_chi2);
}

// The velocity's own doubt at both ends enters dv/dt's covariance, so a
// start-up transient of the velocity estimate is not read as tilt.
void FilterModels::updateAccelerationEstimate(State& s) const {
  if (s.window_start) {
    const double dt = hal::toSeconds(s.t - *s.window_start);
    if (dt < config.gravity_accel_window_s) return;
    s.dv_dt = (s.v - s.v_at_window_start) / dt;
    s.dv_dt_covariance = (s.P.block<3, 3>(kV, kV) + s.P_v_at_window_start) / (dt * dt);
  }
  s.window_start = s.t;
  s.v_at_window_start = s.v;
  s.P_v_at_window_start = s.P.block<3, 3>(kV, kV);
}

// Specific force in the robot frame: R^T (0, 0, g) + w x v + dv/dt (the
// robot's acceleration: starts and stops would otherwise read as tilt);
// used only when |f| is close to g.
UpdateResult FilterModels::updateGravity(State& s, const hal::ImuSample& m) const {
  const Eigen::Vector3d f_robot = R_robot_imu * m.linear_acceleration_m_s2;
  const double excess = std::abs(f_robot.norm() - config.gravity_m_s2);
  if (excess > config.gravity_accel_tolerance_m_s2)
    return rejection(Outcome::skipped, "accelerating: |f| differs from g by " + std::to_string(excess) + " m/s^2");
  const Eigen::Vector3d g_robot = s.R.transpose() * Eigen::Vector3d(0, 0, config.gravity_m_s2);
  Eigen::Matrix<double, 3, kN> H = Eigen::Matrix<double, 3, kN>::Zero();
  H.block<3, 3>(0, kTheta) = geometry::skew(g_robot);
  H.block<3, 3>(0, kV) = geometry::skew(s.w);
  H.block<3, 3>(0, kW) = -geometry::skew(s.v);
  H.block<3, 3>(0, kBa).setIdentity();
  const Eigen::Vector3d residual = f_robot - (g_robot + s.w.cross(s.v) + s.dv_dt + s.ba);
  const double sigma2 = config.accel_noise_m_s2 * config.accel_noise_m_s2 +
                        config.gravity_unmodelled_accel_m_s2 * config.gravity_unmodelled_accel_m_s2;
  return kalmanUpdate<3>(s, residual, H, Eigen::Matrix3d(Eigen::Matrix3d::Identity() * sigma2 + s.dv_dt_covariance),
                         config.gravity.gate_chi2);
}

// A measured mean body twist (v, w) over an interval.
UpdateResult FilterModels::updateTwist(State& s, const Vector6d& twist, const Matrix6d& noise, double gate_chi2) {
  Eigen::Matrix<double, 6, kN> H = Eigen::Matrix<double, 6, kN>::Zero();
  H.block<3, 3>(0, kV).setIdentity();
  H.block<3, 3>(3, kW).setIdentity();
  Vector6d residual;
  residual << twist.head<3>() - s.v, twist.tail<3>() - s.w;
  return kalmanUpdate<6>(s, residual, H, noise, gate_chi2);
}

// Differential VO: Log(T_r1_r2) / dt is the mean body twist (v, w) plus
// VO's own bias per metre times the forward speed.
UpdateResult FilterModels::updateVo(State& s, const VoIncrement& m) const {
  if (vo_fused_rows.empty()) return rejection(Outcome::skipped, "vo: no twist component fused (vo_fuse)");
  const double dt = hal::toSeconds(m.stamp - m.stamp_from);
  const Eigen::Isometry3d T_r1_r2 = T_robot_camera * m.T_from_to_camera * T_robot_camera.inverse();
  const Matrix6d Ad = geometry::adjointSE3(T_robot_camera);
  const Vector6d twist = geometry::logSE3(T_r1_r2) / dt;
  const Matrix6d noise = Ad * m.covariance * Ad.transpose() * (config.vo_covariance_scale / (dt * dt));
  Eigen::Matrix<double, 6, kN> H = Eigen::Matrix<double, 6, kN>::Zero();
  H.block<3, 3>(0, kV).setIdentity();
  H.block<3, 3>(3, kW).setIdentity();
  H.col(kV) += s.vb;
  H.block<6, 6>(0, kVb) = Matrix6d::Identity() * s.v.x();
  Vector6d predicted;
  predicted << s.v, s.w;
  predicted += s.vb * s.v.x();
  const Vector6d residual = twist - predicted;
  if (vo_fused_rows.size() == 6) return kalmanUpdate<6>(s, residual, H, noise, config.vo.gate_chi2);
  using Rows = Eigen::Matrix<double, Eigen::Dynamic, 1>;
  using RowsByState = Eigen::Matrix<double, Eigen::Dynamic, kN>;
  using RowsByRows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic>;
  return kalmanUpdate<Eigen::Dynamic>(s, Rows(residual(vo_fused_rows)), RowsByState(H(vo_fused_rows, Eigen::all)),
                                      RowsByRows(noise(vo_fused_rows, vo_fused_rows)), config.vo.gate_chi2);
}

// Differential odometry pose, as VO but already in the robot frame. The
// twist alone would leave the pose one interval behind whenever the motion
// changes (the mean twist of an interval is known only at its end), so the
// pose is then also pulled onto the filter's pose at the interval's start
// times the increment (the start's own doubt is not re-counted: its
// correlation with the current state is not kept).
UpdateResult FilterModels::updateOdometry(State& s, const OdometryIncrement& m, const State* at_start) const {
  const double dt = hal::toSeconds(m.stamp - m.stamp_from);
  const Vector6d twist = geometry::logSE3(m.T_from_to_robot) / dt;
  UpdateResult r = updateTwist(s, twist, Matrix6d(m.covariance / (dt * dt)), config.odometry.gate_chi2);
  if (!r.ok() || at_start == nullptr) return r;
  const Eigen::Isometry3d T_start = poseTwistOf(*at_start).T_odom_robot, T_now = poseTwistOf(s).T_odom_robot;
  // Both the residual and the increment's covariance are right perturbations of the pose now.
  const Vector6d residual = geometry::logSE3(T_now.inverse() * T_start * m.T_from_to_robot);
  Eigen::Matrix<double, 6, kN> H = Eigen::Matrix<double, 6, kN>::Zero();
  H.block<6, 6>(0, kP).setIdentity();
  kalmanUpdate<6>(s, residual, H, m.covariance, 0.0);  // the twist's gate has judged this increment
  return r;
}

}  // namespace tslam::estimation::ekf_detail
