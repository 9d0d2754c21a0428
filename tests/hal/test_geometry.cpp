// The geometry core's roll-pitch-yaw convention, as config files use it.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "tslam/geometry/rotation.hpp"

namespace geometry = tslam::geometry;

TEST_CASE("a config pose [x y z roll pitch yaw] round-trips, any other length is refused", "[geometry]") {
  const auto T = geometry::poseFromXyzRpy({1.0, -2.0, 0.5, 0.1, -0.2, 2.5});
  CHECK(T.translation().isApprox(Eigen::Vector3d(1.0, -2.0, 0.5)));
  const Eigen::Vector3d rpy = geometry::rpyFromRotation(T.linear());
  CHECK(rpy.isApprox(Eigen::Vector3d(0.1, -0.2, 2.5), 1e-12));
  CHECK(geometry::yawOf(T.linear()) == Approx(2.5));
  // Yaw turns x into y: the Z-Y-X convention, not X-Y-Z.
  const auto yaw90 = geometry::poseFromXyzRpy({0, 0, 0, 0, 0, std::numbers::pi / 2});
  CHECK((yaw90.linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY()));
  CHECK_THROWS_WITH(geometry::poseFromXyzRpy({0.35, 0.0, 0.55}), Catch::Matchers::Contains("needs 6 values, got 3"));
  CHECK_THROWS_AS(geometry::poseFromXyzRpy({}), std::invalid_argument);
}
