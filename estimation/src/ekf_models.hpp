#pragma once
// The EKF's state, its motion model and its measurement models (wheels,
// gyro, gravity, VO, odometry poses), private to the filter: ekf.cpp keeps
// the time-ordered entries, re-filtering and the pose queries.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "tslam/estimation/ekf.hpp"
#include "tslam/geometry/lie.hpp"

namespace tslam::estimation::ekf_detail {

constexpr int kN = 27;  // error-state dimension
using MatrixNd = Eigen::Matrix<double, kN, kN>;
// Offsets of the error-state blocks.
constexpr int kP = 0, kTheta = 3, kV = 6, kW = 9, kBg = 12, kBa = 15, kC = 18, kVb = 21;

struct State {
  hal::Time t{};
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  Eigen::Vector3d bg = Eigen::Vector3d::Zero();
  Eigen::Vector3d ba = Eigen::Vector3d::Zero();
  Eigen::Vector3d c = Eigen::Vector3d::Zero();  // wheel calibration
  Vector6d vb = Vector6d::Zero();               // VO bias per metre driven forward
  MatrixNd P = MatrixNd::Identity();
  // The robot's own acceleration dv/dt (robot frame), differenced from the
  // velocity estimate over gravity_accel_window_s; kept in the state so that
  // re-filtering reproduces it.
  Eigen::Vector3d dv_dt = Eigen::Vector3d::Zero();
  Eigen::Matrix3d dv_dt_covariance = Eigen::Matrix3d::Zero();
  Eigen::Vector3d v_at_window_start = Eigen::Vector3d::Zero();
  Eigen::Matrix3d P_v_at_window_start = Eigen::Matrix3d::Zero();
  std::optional<hal::Time> window_start;
};

inline UpdateResult rejection(Outcome outcome, std::string reason) { return {outcome, std::move(reason), 0.0}; }

// Squared Mahalanobis gate and Joseph-form update of the error state,
// then injection of the correction into the nominal state.
template <int M>
UpdateResult kalmanUpdate(State& s, const Eigen::Matrix<double, M, 1>& residual, const Eigen::Matrix<double, M, kN>& H,
                          const Eigen::Matrix<double, M, M>& noise, double gate_chi2) {
  const Eigen::Matrix<double, M, M> S = H * s.P * H.transpose() + noise;
  const Eigen::LDLT<Eigen::Matrix<double, M, M>> S_ldlt(S);
  const double d2 = residual.dot(S_ldlt.solve(residual));
  if (!std::isfinite(d2)) return rejection(Outcome::invalid, "innovation covariance is singular");
  if (gate_chi2 > 0 && d2 > gate_chi2) {
    std::ostringstream why;
    why << "squared Mahalanobis distance " << d2 << " above the gate " << gate_chi2;
    return {Outcome::gated, why.str(), d2};
  }
  const Eigen::Matrix<double, kN, M> K = S_ldlt.solve(H * s.P).transpose();
  const Eigen::Matrix<double, kN, 1> dx = K * residual;
  const MatrixNd I_KH = MatrixNd::Identity() - K * H;
  s.P = I_KH * s.P * I_KH.transpose() + K * noise * K.transpose();
  s.P = 0.5 * (s.P + s.P.transpose());
  const Eigen::Isometry3d step = geometry::expSE3(dx.segment<6>(kP));  // the pose error is an SE(3) right perturbation
  s.p += s.R * step.translation();
  s.R = s.R * step.linear();
  s.v += dx.segment<3>(kV);
  s.w += dx.segment<3>(kW);
  s.bg += dx.segment<3>(kBg);
  s.ba += dx.segment<3>(kBa);
  s.c += dx.segment<3>(kC);
  s.vb += dx.segment<6>(kVb);
  return {Outcome::accepted, {}, d2};
}

PoseTwist poseTwistOf(const State& s);

// The models, with the configuration and the mountings they use.
struct FilterModels {
  explicit FilterModels(EkfConfig c);

  EkfConfig config;
  Eigen::Matrix3d R_robot_imu;
  Eigen::Isometry3d T_robot_camera;
  std::vector<int> vo_fused_rows;  // config.vo_fuse's true entries

  // The pose error xi (T_true = T Exp(xi)) is carried through a constant
  // twist step exactly by the adjoint of the step's inverse: a heading error
  // of tens of degrees stays a Gaussian in xi (the "banana" of dead
  // reckoning), where additive odom-frame position errors would not.
  void predictStep(State& s, double dt) const;
  void predict(State& s, hal::Time t) const;
  // Wheels measure (vx (1 + cx), vy + cy vx, vz, wx, wy, wz + cw vx).
  UpdateResult updateWheel(State& s, const WheelVelocity& m) const;
  UpdateResult updateGyro(State& s, const hal::ImuSample& m) const;
  // The velocity's own doubt at both ends enters dv/dt's covariance, so a
  // start-up transient of the velocity estimate is not read as tilt.
  void updateAccelerationEstimate(State& s) const;
  // Specific force in the robot frame: R^T (0, 0, g) + w x v + dv/dt (the
  // robot's acceleration: starts and stops would otherwise read as tilt);
  // used only when |f| is close to g.
  UpdateResult updateGravity(State& s, const hal::ImuSample& m) const;
  // A measured mean body twist (v, w) over an interval.
  static UpdateResult updateTwist(State& s, const Vector6d& twist, const Matrix6d& noise, double gate_chi2);
  // Differential VO: Log(T_r1_r2) / dt is the mean body twist (v, w) plus
  // VO's own bias per metre times the forward speed.
  UpdateResult updateVo(State& s, const VoIncrement& m) const;
  // Differential odometry pose, as VO but already in the robot frame. The
  // twist alone would leave the pose one interval behind whenever the motion
  // changes (the mean twist of an interval is known only at its end), so the
  // pose is then also pulled onto the filter's pose at the interval's start
  // times the increment (the start's own doubt is not re-counted: its
  // correlation with the current state is not kept).
  UpdateResult updateOdometry(State& s, const OdometryIncrement& m, const State* at_start) const;
};

}  // namespace tslam::estimation::ekf_detail
