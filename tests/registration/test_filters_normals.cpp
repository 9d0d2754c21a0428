// Filters (seedable, deterministic), floor removal, normals and planarity.
#include <catch2/catch.hpp>
#include <cmath>
#include <set>

#include "tslam/registration/filters.hpp"
#include "tslam/registration/prepared_cloud.hpp"
#include "tslam/registration/synthetic.hpp"

namespace reg = tslam::registration;

namespace {

reg::PointCloud grid(int n, double step) {
  reg::PointCloud c;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) c.positions.emplace_back(step * i, step * j, 0.0f);
  return c;
}

reg::PointCloud room() {
  reg::synthetic::ScanConfig scan;
  scan.spacing_m = 0.2;
  return reg::synthetic::roomScan({8, 6, 3}, Eigen::Isometry3d(Eigen::Translation3d(0.5, 0.3, 1.0)), scan);
}

}  // namespace

TEST_CASE("range filter keeps points between near and far") {
  reg::PointCloud c;
  for (float r : {0.2f, 1.0f, 5.0f, 50.0f}) c.positions.emplace_back(r, 0.0f, 0.0f);
  const auto kept = reg::rangeFilter(c, 0.5, 10.0);
  REQUIRE(kept.size() == 2);
  CHECK(kept.positions[0].x() == 1.0f);
  CHECK(kept.positions[1].x() == 5.0f);
}

TEST_CASE("voxel sampling keeps one measured point per voxel") {
  const auto c = grid(40, 0.05);  // 2 m x 2 m, 0.05 m apart
  const auto sampled = reg::voxelDownsample(c, 0.5);
  CHECK(sampled.size() == 16);
  std::set<std::tuple<int, int>> voxels;
  for (const auto& p : sampled.positions) {
    CHECK(std::find(c.positions.begin(), c.positions.end(), p) != c.positions.end());
    voxels.insert({static_cast<int>(std::floor(p.x() / 0.5)), static_cast<int>(std::floor(p.y() / 0.5))});
  }
  CHECK(voxels.size() == 16);
  CHECK_THROWS_AS(reg::voxelDownsample(c, 0.0), std::invalid_argument);
}

TEST_CASE("random sampling is reproducible per seed and keeps order") {
  const auto c = grid(30, 0.1);
  const auto a = reg::randomDownsample(c, 100, 7);
  const auto b = reg::randomDownsample(c, 100, 7);
  const auto other = reg::randomDownsample(c, 100, 8);
  REQUIRE(a.size() == 100);
  CHECK(a.positions == b.positions);
  CHECK(a.positions != other.positions);
  CHECK(reg::randomDownsample(c, 5000, 7).size() == c.size());
  CHECK(reg::uniformThenRandom(c, 0.25, 50, 3).size() == 50);
  CHECK(reg::uniformThenRandom(c, 0.25, 50, 3).positions == reg::uniformThenRandom(c, 0.25, 50, 3).positions);
}

TEST_CASE("RANSAC floor removal finds the floor below the sensor") {
  const auto scan = room();
  reg::FloorConfig config;
  config.min_sensor_height_m = 0.5;
  const auto out = reg::removeFloor(scan, config, 3);
  REQUIRE(out.plane.has_value());
  CHECK(out.plane->z() > 0.99);
  CHECK((*out.plane)[3] == Approx(1.0).margin(0.03));  // the sensor is 1 m above the floor
  CHECK(out.removed > scan.size() / 6);
  const auto left_on_floor = std::count_if(out.remaining.positions.begin(), out.remaining.positions.end(),
                                           [](const Eigen::Vector3f& p) { return std::abs(p.z() + 1.0f) < 0.01f; });
  CHECK(left_on_floor < static_cast<long>(out.removed / 100));
  CHECK(reg::removeFloor(scan, config, 3).remaining.positions == out.remaining.positions);
}

TEST_CASE("normals face the sensor and planarity separates planes from lines") {
  reg::PointCloud c = grid(20, 0.1);
  for (auto& p : c.positions) p.z() = -1.0f;
  for (int i = 0; i < 30; ++i) c.positions.emplace_back(5.0f + 0.05f * i, 5.0f, 0.0f);  // a line
  const auto prepared = reg::PreparedCloud::build(c, reg::NormalConfig{});
  REQUIRE(prepared.normals().size() == c.size());
  CHECK(prepared.normals()[50].z() == Approx(1.0).margin(1e-4));  // towards the sensor above the plane
  CHECK(prepared.planarity()[50] > 0.3f);
  CHECK(prepared.planarity()[c.size() - 10] < 0.05f);
}

TEST_CASE("normals do not depend on the thread count") {
  const auto scan = room();
  reg::NormalConfig one, four;
  four.threads = 4;
  const auto a = reg::PreparedCloud::build(scan, one);
  const auto b = reg::PreparedCloud::build(scan, four);
  CHECK(a.normals() == b.normals());
  CHECK(a.planarity() == b.planarity());
}
