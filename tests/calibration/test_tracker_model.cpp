// Calibration from a laser-tracker model: a synthetic robot and sensor
// measured with tracker noise, plane and circle fits, and point sets that
// are mislabelled, too small or ambiguous.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "tslam/geometry/rotation.hpp"
#include "tslam/estimation/calibration/synthetic_tracker.hpp"
#include "tslam/estimation/calibration/tracker_model.hpp"
#include "tslam/estimation/ekf.hpp"

using namespace tslam::estimation::calibration;
using Catch::Contains;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kTrackerNoise = 5e-5;  // 50 um per coordinate, a laser tracker at a few metres

Eigen::Isometry3d pose(double x, double y, double z, double roll, double pitch, double yaw) {
  return tslam::geometry::poseFromXyzRpy({x, y, z, roll, pitch, yaw});
}

// The synthetic survey, with poses slightly tilted so no angle is trivially 0.
struct Model : SyntheticTrackerSurvey {
  Model() {
    T_tracker_robot = pose(3.1, -1.2, -0.4, 0.2 * kDeg, -0.3 * kDeg, 37.0 * kDeg);
    T_robot_sensor = pose(0.25, -0.02, 0.75, 1.5 * kDeg, -0.8 * kDeg, -90.0 * kDeg);
    noise_m = kTrackerNoise;
  }
};

std::vector<LabelledPoint> measure(Model model, unsigned seed, bool sensor_z_mark = true) {
  model.seed = seed;
  model.sensor_z_mark = sensor_z_mark;
  return model.measure();
}

double rotationErrorDeg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() / kDeg;
}

}  // namespace

TEST_CASE("plane and circle fits recover known geometry") {
  const Eigen::Isometry3d T = pose(1, 2, 3, 20 * kDeg, -10 * kDeg, 50 * kDeg);
  std::vector<Eigen::Vector3d> circle;
  for (int k = 0; k < 7; ++k) {  // an arc of 7 points over 3/4 of a turn
    const double a = 1.5 * std::numbers::pi * k / 6.0;
    circle.push_back(T * Eigen::Vector3d(0.1 + 0.04 * std::cos(a), -0.2 + 0.04 * std::sin(a), 0.5));
  }
  const CircleFit c = fitCircle(circle);
  CHECK((c.centre - T * Eigen::Vector3d(0.1, -0.2, 0.5)).norm() < 1e-9);
  CHECK(c.radius_m == Approx(0.04).margin(1e-9));
  CHECK(std::abs(c.normal.dot(T.linear().col(2))) == Approx(1.0).margin(1e-9));
  CHECK(c.rms_m < 1e-9);

  std::vector<Eigen::Vector3d> plane = circle;
  plane.push_back(T * Eigen::Vector3d(0.1, -0.2, 0.5 + 0.01));  // one point 1 cm off the plane
  const PlaneFit p = fitPlane(plane);
  CHECK(p.worst == 7);
  CHECK(p.max_m > 0.008);
  CHECK_THROWS_WITH(fitPlane({{0, 0, 0}, {1, 1, 1}, {2, 2, 2}}), Contains("collinear"));
}

TEST_CASE("tracker model recovers the extrinsic within the measurement noise") {
  const Model model;
  const TrackerModelResult r = calibrateFromTrackerModel(measure(model, 1), model.config());
  // 50 um points, marks 6-20 cm from the origin: tens of microns and a few
  // hundredths of a degree.
  CHECK((r.T_robot_sensor.translation() - model.T_robot_sensor.translation()).norm() < 3e-4);
  CHECK(rotationErrorDeg(r.T_robot_sensor, model.T_robot_sensor) < 0.1);
  CHECK((r.T_tracker_robot.translation() - model.T_tracker_robot.translation()).norm() < 3e-4);
  REQUIRE(r.features.size() == 4);
  for (const FeatureReport& f : r.features) {
    CHECK(f.rms_m > 0.2 * kTrackerNoise);
    CHECK(f.rms_m < 3.0 * kTrackerNoise);
  }
  CHECK(r.features[1].label == "robot_circle");
  CHECK(r.features[1].radius_m == Approx(0.03).margin(1e-4));
}

TEST_CASE("a sensor whose face is not horizontal needs its z mark") {
  Model model;
  model.T_robot_sensor = pose(0.35, 0.0, 0.55, -90 * kDeg, 0.0, -90 * kDeg);  // camera optical frame
  const TrackerModelResult r = calibrateFromTrackerModel(measure(model, 2), model.config());
  CHECK((r.T_robot_sensor.translation() - model.T_robot_sensor.translation()).norm() < 3e-4);
  CHECK(rotationErrorDeg(r.T_robot_sensor, model.T_robot_sensor) < 0.1);
  CHECK_THROWS_WITH(calibrateFromTrackerModel(measure(model, 2, false), model.config()),
                    Contains("sensor_plane") && Contains("sensor_z_mark"));
}

TEST_CASE("a mislabelled point is reported with its label and line") {
  const Model model;
  auto points = measure(model, 3);
  std::size_t moved_line = 0;
  for (LabelledPoint& p : points)
    if (p.label == "sensor_circle") {  // a rim point recorded as a robot plate point
      p.label = "robot_plane";
      moved_line = p.line;
      break;
    }
  CHECK_THROWS_WITH(
      calibrateFromTrackerModel(points, model.config()),
      Contains("'robot_plane'") && Contains("line " + std::to_string(moved_line)) && Contains("mislabelled"));
}

TEST_CASE("too small, unknown or missing point sets are errors naming the label") {
  const Model model;
  auto points = measure(model, 4);
  std::vector<LabelledPoint> few;
  int circle_points = 0;
  for (const LabelledPoint& p : points)
    if (p.label != "robot_circle" || ++circle_points <= 3) few.push_back(p);
  CHECK_THROWS_WITH(calibrateFromTrackerModel(few, model.config()), Contains("'robot_circle': 3 point(s), at least 5"));

  std::vector<LabelledPoint> no_mark;
  for (const LabelledPoint& p : points)
    if (p.label != "sensor_x_mark") no_mark.push_back(p);
  CHECK_THROWS_WITH(calibrateFromTrackerModel(no_mark, model.config()), Contains("'sensor_x_mark': 0 point(s)"));

  points[5].label = "robot_planee";
  CHECK_THROWS_WITH(calibrateFromTrackerModel(points, model.config()),
                    Contains("unknown label 'robot_planee' at line 7"));
}

TEST_CASE("a circle of the wrong size is caught against the drawing") {
  const Model model;
  TrackerModelConfig c = model.config();
  c.sensor.circle_radius_m = 0.04;
  CHECK_THROWS_WITH(calibrateFromTrackerModel(measure(model, 5), c), Contains("sensor_circle") && Contains("radius"));
}
