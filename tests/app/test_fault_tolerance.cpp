#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>
#include <numbers>

#include "tslam/app/fault_tolerance.hpp"

using namespace tslam;
using namespace tslam::app;
using registration::Matrix6d;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// The EKF increment's information for a step: isotropic sigmas.
Matrix6d odometryInformation(double sigma_m, double sigma_deg) {
  Matrix6d info = Matrix6d::Zero();
  info.diagonal().head<3>().setConstant(1.0 / (sigma_m * sigma_m));
  info.diagonal().tail<3>().setConstant(1.0 / (sigma_deg * kDeg * sigma_deg * kDeg));
  return info;
}

// A successful match that moved the robot by T.
registration::RegistrationResult matchOf(const Eigen::Isometry3d& T, double fitness = 0.9) {
  registration::RegistrationResult r;
  r.T_target_source = T;
  r.fitness = fitness;
  r.converged = true;
  return r;
}

Eigen::Isometry3d step(double x, double y = 0.0, double yaw_deg = 0.0) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, 0.0);
  T.linear() = Eigen::AngleAxisd(yaw_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

}  // namespace

TEST_CASE("rule (e): a match below the fitness threshold is not used, unless the rule is off") {
  FaultToleranceConfig config;
  const Matrix6d info = odometryInformation(0.03, 0.3);
  CHECK(judgeSmsIncrement(matchOf(step(1.0), 0.25), step(1.0), info, false, config) == SmsVerdict::low_fitness);
  CHECK(judgeSmsIncrement(matchOf(step(1.0), 0.35), step(1.0), info, false, config) == SmsVerdict::accepted);
  config.check_fitness = false;
  CHECK(judgeSmsIncrement(matchOf(step(1.0), 0.25), step(1.0), info, false, config) == SmsVerdict::accepted);
}

TEST_CASE("rule (d): a match that tilts the robot unlike the EKF is not used") {
  FaultToleranceConfig config;  // 2 deg
  const Matrix6d info = odometryInformation(0.03, 10.0);
  Eigen::Isometry3d pitched = step(1.0);
  pitched.linear() = Eigen::AngleAxisd(3 * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix();
  CHECK(judgeSmsIncrement(matchOf(pitched), step(1.0), info, false, config) == SmsVerdict::out_of_plane);
  // A turn about the vertical is not a tilt.
  CHECK(judgeSmsIncrement(matchOf(step(1.0, 0.0, 3.0)), step(1.0, 0.0, 3.0), info, false, config) ==
        SmsVerdict::accepted);
  config.check_planar_motion = false;
  CHECK(judgeSmsIncrement(matchOf(pitched), step(1.0), info, false, config) == SmsVerdict::accepted);
}

TEST_CASE("rule (a): a match far from the EKF increment is not used, by the absolute limits") {
  FaultToleranceConfig config;                              // 0.5 m, 5 deg
  const Matrix6d loose = odometryInformation(10.0, 100.0);  // the chi-square gate cannot fire
  CHECK(judgeSmsIncrement(matchOf(step(1.6)), step(1.0), loose, false, config) == SmsVerdict::ekf_disagreement);
  CHECK(judgeSmsIncrement(matchOf(step(1.0, 0.0, 6.0)), step(1.0), loose, false, config) ==
        SmsVerdict::ekf_disagreement);
  CHECK(judgeSmsIncrement(matchOf(step(1.4)), step(1.0), loose, false, config) == SmsVerdict::accepted);
  // The feature fallback's match passed its own gate instead.
  CHECK(judgeSmsIncrement(matchOf(step(1.6)), step(1.0), loose, true, config) == SmsVerdict::accepted);
  config.check_ekf_agreement = false;
  CHECK(judgeSmsIncrement(matchOf(step(1.6)), step(1.0), loose, false, config) == SmsVerdict::accepted);
}

TEST_CASE("rule (a): on a short step, a slide well inside the absolute limits is beyond the increment's sigmas") {
  // The camera room's failure: an 8 cm step in a U-turn, the EKF good to about
  // a centimetre there, ICP sliding 6 cm along a wall.
  FaultToleranceConfig config;
  const Matrix6d info = odometryInformation(0.0116, 0.116);
  const Eigen::Isometry3d ekf = step(0.08, 0.0, 10.0);
  CHECK(judgeSmsIncrement(matchOf(ekf * step(0.045, -0.045)), ekf, info, false, config) ==
        SmsVerdict::ekf_disagreement);
  // Within 2 sigma it is the match's to correct.
  CHECK(judgeSmsIncrement(matchOf(ekf * step(0.015, -0.015, 0.2)), ekf, info, false, config) == SmsVerdict::accepted);
  // The same slide on a 1 m step (sigma 3 cm, 0.3 deg) is within its doubt.
  CHECK(judgeSmsIncrement(matchOf(step(1.045, -0.045)), step(1.0), odometryInformation(0.03, 0.3), false, config) ==
        SmsVerdict::accepted);
}

TEST_CASE("a failed registration is never used") {
  registration::RegistrationResult failed = matchOf(step(1.0));
  failed.failure = "only 3 correspondences";
  CHECK(judgeSmsIncrement(failed, step(1.0), odometryInformation(0.03, 0.3), false, FaultToleranceConfig{}) ==
        SmsVerdict::failed);
}

TEST_CASE(
    "rule (f) and the sigma floor: the edge information is ICP's times the fitness, never tighter than the floor") {
  FaultToleranceConfig config;  // floor 0.05 m: at most 400 in translation
  registration::RegistrationResult r = matchOf(step(1.0), 0.5);
  r.information = Matrix6d::Identity() * 100.0;
  Matrix6d info = matchInformation(r, config, true, Matrix6d::Zero());
  CHECK(info(0, 0) == Approx(50.0));
  CHECK(info(5, 5) == Approx(50.0));
  config.fitness_weighting = false;
  CHECK(matchInformation(r, config, true, Matrix6d::Zero())(0, 0) == Approx(100.0));
  // A confident match is scaled down as a whole to the floor in its strongest direction.
  r.information.diagonal() << 4000, 1000, 1000, 8000, 8000, 8000;
  info = matchInformation(r, config, true, Matrix6d::Zero());
  CHECK(info(0, 0) == Approx(400.0));
  CHECK(info(1, 1) == Approx(100.0));
  CHECK(info(3, 3) == Approx(800.0));
}

TEST_CASE("degenerate directions take the caller's information, not the match's") {
  FaultToleranceConfig config;
  config.fitness_weighting = false;
  registration::RegistrationResult r = matchOf(step(1.0));
  r.information = Matrix6d::Identity() * 300.0;
  registration::Vector6d along_x = registration::Vector6d::Zero();
  along_x[0] = 1.0;  // a featureless corridor's axis
  r.degenerate_directions.push_back(along_x);
  const Matrix6d odometry = odometryInformation(0.1, 1.0);  // 100 in translation
  const Matrix6d info = matchInformation(r, config, true, odometry);
  CHECK(info(0, 0) == Approx(100.0));  // the odometry's along the axis
  CHECK(info(1, 1) == Approx(300.0));  // the match's elsewhere
  CHECK(info(0, 1) == Approx(0.0).margin(1e-9));
  // A neighbour edge has no odometry there: no information along the axis.
  CHECK(matchInformation(r, config, true, Matrix6d::Zero())(0, 0) == Approx(0.0).margin(1e-9));
  // Handling off: the match's own, noise-made information stays.
  CHECK(matchInformation(r, config, false, odometry)(0, 0) == Approx(300.0));
}
