#pragma once
// Sensor-to-robot calibration by least squares over motion pairs (hand-eye,
// AX = XB): the robot's motion Tr between two instants, measured by a
// reference (a ceiling camera over a grid, a total station), and the sensor's
// own motion Ts over the same interval (scan matching) satisfy
//   Tr * M = M * Ts,   M = T_robot_sensor.
// Solved in closed form (rotation from the rotation axes, Park & Martin 1994;
// translation by linear least squares; a single rotation axis, as in planar
// driving, takes the angle about it from the translations), then refined by
// robust Gauss-Newton/LM over all pairs. Directions the motions do not excite
// (planar motion: the vertical offset) keep the configured value and are
// reported.
//
// Perturbation of M used for the covariance and the directions (robot frame):
// delta = [rho; phi], t_M += rho (metres), R_M = Exp(phi) * R_M (radians).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <stdexcept>
#include <string>
#include <vector>

#include "tslam/geometry/lie.hpp"
#include "tslam/hal/time.hpp"

namespace tslam::estimation::calibration {

using geometry::Matrix6d;
using geometry::Vector6d;

// Calibration cannot proceed (too few usable pairs, no rotation, a
// degenerate point set); the message says what is missing.
class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One interval [t0, t1]: the robot's motion from the reference and the
// sensor's from its own data. `sensor_valid` false (with a reason) marks a
// failed match; the pair is rejected and reported.
struct MotionPair {
  hal::Time t0{}, t1{};
  Eigen::Isometry3d T_robot0_robot1 = Eigen::Isometry3d::Identity();    // Tr
  Eigen::Isometry3d T_sensor0_sensor1 = Eigen::Isometry3d::Identity();  // Ts
  bool sensor_valid = true;
  std::string failure;  // why the sensor motion is unusable
};

enum class RobustKernel { none, huber, cauchy };

struct HandEyeConfig {
  // A pair that neither translates nor rotates this much informs nothing.
  double min_translation_m = 0.05;
  double min_rotation_deg = 2.0;
  // Pairs rotating at least this much enter the closed-form rotation.
  double axis_min_rotation_deg = 3.0;
  std::size_t min_pairs = 10;  // usable pairs needed
  // Expected error of one pair's motion (reference + sensor), per axis.
  double pair_sigma_m = 0.01;
  double pair_sigma_deg = 0.2;
  RobustKernel kernel = RobustKernel::huber;
  double kernel_width = 2.0;  // in sigmas of the normalised residual
  int max_iterations = 50;
  // A direction of M whose predicted standard deviation (from the motions'
  // geometry and pair_sigma) exceeds this (metres, or radians at 1 m) is not
  // excited: it keeps the configured value.
  double max_excited_sigma = 0.02;
  // Uncertainty assigned to a configured value kept in an unexcited
  // direction (reported in the covariance).
  double configured_sigma = 0.01;
  double outlier_sigmas = 5.0;  // pairs with a larger normalised residual are reported as outliers
};

struct PairResidual {
  std::size_t pair = 0;  // index into the input pairs
  double translation_m = 0.0;
  double rotation_deg = 0.0;
  double normalised = 0.0;  // sqrt(r' W r) with the nominal pair sigmas
  double weight = 1.0;      // robust kernel weight at the solution
  bool outlier = false;
};

struct RejectedPair {
  std::size_t pair = 0;
  std::string reason;
};

// A direction of M the motions did not excite, in the perturbation above.
struct UnexcitedDirection {
  Vector6d direction = Vector6d::Zero();  // unit
  double predicted_sigma = 0.0;           // what the data alone would give (inf: none)
  std::string description;                // e.g. "translation along robot z (vertical offset)"
};

struct HandEyeResult {
  Eigen::Isometry3d T_robot_sensor = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_robot_sensor_closed_form = Eigen::Isometry3d::Identity();
  // 6x6 covariance of M (perturbation above), scaled by variance_factor;
  // unexcited directions carry configured_sigma^2.
  Matrix6d covariance = Matrix6d::Zero();
  double variance_factor = 1.0;  // a-posteriori: robust chi^2 / degrees of freedom
  std::vector<UnexcitedDirection> unexcited;
  std::vector<PairResidual> residuals;  // one per used pair
  std::vector<RejectedPair> rejected;
  double rms_translation_m = 0.0;
  double rms_rotation_deg = 0.0;
  std::size_t outliers = 0;
  int iterations = 0;
  bool single_rotation_axis = false;  // all rotations about one axis (planar driving)
};

// Throws CalibrationError when fewer than min_pairs pairs are usable or no
// pair rotates enough to find the rotation.
HandEyeResult calibrateHandEye(const std::vector<MotionPair>& pairs, const Eigen::Isometry3d& T_robot_sensor_configured,
                               const HandEyeConfig& config);

// "translation along robot z (vertical offset)", "rotation about robot x", or
// the components of a mixed direction.
std::string describeDirection(const Vector6d& direction);

}  // namespace tslam::estimation::calibration
