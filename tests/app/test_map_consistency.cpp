// The map-consistency figure (mean map entropy): a map drawn twice, as an
// unclosed loop draws it, scores higher than the same map drawn once, in 3D
// and in the plane; no neighbourhoods, no figure.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "tslam/app/survey_map.hpp"

using tslam::app::mapConsistency;

namespace {

// Walls of a 10 m x 4 m x 3 m room (no floor or ceiling), 0.1 m grid, 5 mm noise.
std::vector<Eigen::Vector3f> room(std::mt19937& rng) {
  std::normal_distribution<float> noise(0.f, 0.005f);
  std::vector<Eigen::Vector3f> points;
  for (float z = 0.f; z <= 3.f; z += 0.1f) {
    for (float x = 0.f; x <= 10.f; x += 0.1f)
      for (const float y : {0.f, 4.f}) points.emplace_back(x + noise(rng), y + noise(rng), z + noise(rng));
    for (float y = 0.f; y <= 4.f; y += 0.1f)
      for (const float x : {0.f, 10.f}) points.emplace_back(x + noise(rng), y + noise(rng), z + noise(rng));
  }
  return points;
}

// The same points again, offset: a revisit the map did not close onto.
std::vector<Eigen::Vector3f> drawnTwice(std::vector<Eigen::Vector3f> points, const Eigen::Vector3f& offset) {
  const std::size_t n = points.size();
  for (std::size_t i = 0; i < n; ++i) points.push_back(points[i] + offset);
  return points;
}

std::vector<Eigen::Vector3f> flattened(std::vector<Eigen::Vector3f> points) {
  std::vector<Eigen::Vector3f> slice;
  for (const Eigen::Vector3f& p : points)
    if (std::abs(p.z() - 1.0f) < 0.05f) slice.emplace_back(p.x(), p.y(), 0.f);
  return slice;
}

}  // namespace

TEST_CASE("a map drawn twice scores a higher map entropy than the same map drawn once, in 3D and in the plane") {
  std::mt19937 rng(7);
  const auto once = room(rng);
  const auto twice = drawnTwice(once, {0.15f, 0.12f, 0.f});
  const auto sharp = mapConsistency(once);
  const auto blurred = mapConsistency(twice);
  INFO("once " << sharp.mean_entropy << " over " << sharp.points_scored << ", twice " << blurred.mean_entropy);
  CHECK_FALSE(sharp.planar);
  REQUIRE(sharp.points_scored > 1000);
  CHECK(blurred.mean_entropy > sharp.mean_entropy + 1.0);

  const auto plane_once = mapConsistency(flattened(once));
  const auto plane_twice = mapConsistency(flattened(twice));
  INFO("plane once " << plane_once.mean_entropy << ", twice " << plane_twice.mean_entropy);
  CHECK(plane_once.planar);
  REQUIRE(plane_once.points_scored > 100);
  CHECK(plane_twice.mean_entropy > plane_once.mean_entropy + 1.0);
}

TEST_CASE("a map with no neighbourhoods has no consistency figure") {
  CHECK(std::isnan(mapConsistency({}).mean_entropy));
  const auto sparse = mapConsistency({{0, 0, 0}, {5, 0, 0}, {0, 5, 1}});
  CHECK(sparse.points_scored == 0);
  CHECK(std::isnan(sparse.mean_entropy));
}
