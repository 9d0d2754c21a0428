#include <catch2/catch.hpp>
#include <cmath>

#include "test_support.hpp"
#include "tslam/app/export/radiation_map.hpp"
#include "tslam/hal/sim/world.hpp"

using namespace tslam::app::exports;
namespace ev = tslam::app::eval;
using Catch::Contains;
using tslam::hal::timeFromSeconds;

namespace {

Eigen::Isometry3d at(double x, double y) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, 0.0);
  return T;
}

KeyframeRow keyframe(std::int64_t id, double t, double x, double variance) {
  KeyframeRow k;
  k.id = id;
  k.t_s = t;
  k.p_world = Eigen::Vector3d(x, 0, 0);
  k.covariance_world = Eigen::Vector3d(variance, variance / 4, variance / 9).asDiagonal();
  return k;
}

ReadingRow reading(double t, std::uint32_t counts, std::size_t line) { return {t, counts, 1.0, counts / 100.0, line}; }

// Two keyframes 2 s apart on a straight line along x; the EKF is 1 m to the left.
struct TwoKeyframes {
  std::vector<KeyframeRow> keyframes{keyframe(0, 10.0, 0.0, 0.04), keyframe(1, 12.0, 4.0, 0.16)};
  ev::Trajectory ggo{{timeFromSeconds(10.0), at(0, 0)}, {timeFromSeconds(12.0), at(4, 0)}};
  ev::Trajectory ekf{{timeFromSeconds(10.0), at(0, 1)}, {timeFromSeconds(12.0), at(4, 1)}};
};

}  // namespace

TEST_CASE("a reading is placed on the trajectory interpolated at the middle of its counting interval") {
  TwoKeyframes run;
  const ChainageModel chainage = ChainageModel::alongTrajectory(run.ggo);
  // Counting from 10.5 s to 11.5 s: placed at 11.0 s, half-way between the keyframes.
  const RadiationMap map =
      placeReadings({reading(11.5, 30, 2)}, "r.csv", run.ggo, run.ekf, run.ekf, run.keyframes, chainage);
  REQUIRE(map.readings.size() == 1);
  const PlacedReading& p = map.readings[0];
  CHECK(p.t_placed_s == Approx(11.0));
  CHECK(p.p_world.isApprox(Eigen::Vector3d(2.0, 0.0, 0.0), 1e-9));
  CHECK(p.p_world_ekf.isApprox(Eigen::Vector3d(2.0, 1.0, 0.0), 1e-9));
  CHECK(p.chainage_m == Approx(2.0));
  CHECK(p.chainage_ekf_m == Approx(2.0));  // beside the line, same place along it
  // Covariance linear in time: variance 0.10 along x, 0.025 along y, 0.0111 along z.
  CHECK(p.sigma_m == Approx(std::sqrt(0.10 + 0.025 + 0.1 / 9)));
  CHECK(p.sigma_chainage_m == Approx(std::sqrt(0.10)));

  PlacementOptions at_stamp;
  at_stamp.at_interval_middle = false;
  const RadiationMap stamped =
      placeReadings({reading(11.5, 30, 2)}, "r.csv", run.ggo, run.ekf, run.ekf, run.keyframes, chainage, at_stamp);
  CHECK(stamped.readings[0].p_world.x() == Approx(3.0));
}

TEST_CASE("covarianceAt interpolates between keyframes and holds at the ends") {
  TwoKeyframes run;
  CHECK(covarianceAt(run.keyframes, 9.0)(0, 0) == Approx(0.04));
  CHECK(covarianceAt(run.keyframes, 10.5)(0, 0) == Approx(0.07));
  CHECK(covarianceAt(run.keyframes, 13.0)(0, 0) == Approx(0.16));
}

TEST_CASE("a reading outside the run's time span is an error naming the file and line") {
  TwoKeyframes run;
  const ChainageModel chainage = ChainageModel::alongTrajectory(run.ggo);
  const std::vector<ReadingRow> readings{reading(11.0, 5, 2), reading(30.0, 5, 3)};
  CHECK_THROWS_WITH(
      placeReadings(readings, "run/radiation_readings.csv", run.ggo, run.ekf, run.ekf, run.keyframes, chainage),
      Contains("run/radiation_readings.csv:3:") && Contains("outside the run's time span"));
  // Within the tolerance of the ends: held at the end pose.
  const RadiationMap map =
      placeReadings({reading(13.0, 5, 2)}, "r.csv", run.ggo, run.ekf, run.ekf, run.keyframes, chainage);
  CHECK(map.readings.at(0).p_world.x() == Approx(4.0));
}

TEST_CASE("readings in a gap between keyframes are not placed but counted") {
  TwoKeyframes run;
  PlacementOptions options;
  options.max_keyframe_gap_s = 1.0;
  const RadiationMap map = placeReadings({reading(11.5, 5, 2)}, "r.csv", run.ggo, run.ekf, run.ekf, run.keyframes,
                                         ChainageModel::alongTrajectory(run.ggo), options);
  CHECK(map.readings.empty());
  CHECK(map.unplaced == 1);
}

TEST_CASE("chainage along a trajectory follows its bends") {
  const ev::Trajectory l_path{
      {timeFromSeconds(0), at(0, 0)}, {timeFromSeconds(1), at(10, 0)}, {timeFromSeconds(2), at(10, 5)}};
  const ChainageModel m = ChainageModel::alongTrajectory(l_path);
  CHECK(m.chainage({4, 0.7, 0}) == Approx(4.0));
  CHECK(m.chainage({10.5, 3, 0}) == Approx(13.0));
  CHECK(m.direction({10.5, 3, 0}).isApprox(Eigen::Vector3d::UnitY()));
  CHECK(m.closedLength() == 0.0);
  CHECK(m.separation(2.0, 13.0) == Approx(11.0));
}

TEST_CASE("chainage on the ring: the reference line's frames map back to their chainage, wrapping at the origin") {
  tslam::hal::sim::SimConfig config;
  config.world = "ring";
  const tslam::hal::sim::World world(config);
  const ChainageModel m = ChainageModel::ofWorld(world);
  const double length = world.referenceLength();
  REQUIRE(m.closedLength() == Approx(length));
  for (double c : {0.5, 123.4, 0.5 * length, length - 0.5}) {
    // A point on the floor 1.2 m left of the axis still has the axis' chainage.
    const Eigen::Vector3d p = world.T_world_reference(c) * Eigen::Vector3d(0.0, 1.2, 0.0);
    CHECK(m.chainage(p) == Approx(c).margin(0.01));
    CHECK(m.direction(p).isApprox(world.T_world_reference(c).linear().col(0), 1e-4));
  }
  // A frame past the end wraps to the start.
  CHECK(m.chainage(world.T_world_reference(length + 2.0).translation()) == Approx(2.0).margin(1e-3));
  CHECK(m.separation(length - 1.0, 1.0) == Approx(2.0));
  CHECK(m.separation(100.0, 40.0) == Approx(60.0));
}
