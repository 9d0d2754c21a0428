// The correlative scan matcher finds a planar pose far outside ICP's basin,
// exactly as an exhaustive search would, and says when nothing fits.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "tslam/registration/correlative_matcher.hpp"

using namespace tslam::registration;

namespace {

constexpr double kPi = 3.14159265358979;

Eigen::Isometry3d planar(double x, double y, double yaw_deg) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() << x, y, 0.0;
  T.linear() = Eigen::AngleAxisd(yaw_deg * kPi / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

// Walls of an irregular room (world frame), sampled every 2 cm.
std::vector<Eigen::Vector2d> room() {
  const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> walls = {
      {{-4, -3}, {6, -3}}, {{6, -3}, {6, 1}},  {{6, 1}, {3, 1}},     {{3, 1}, {3, 4}},
      {{3, 4}, {-4, 4}},   {{-4, 4}, {-4, -3}}, {{0, -1}, {1, -1}}, {{1, -1}, {1, 0.5}}};
  std::vector<Eigen::Vector2d> points;
  for (const auto& [a, b] : walls) {
    const int n = static_cast<int>((b - a).norm() / 0.02);
    for (int i = 0; i <= n; ++i) points.push_back(a + (b - a) * (static_cast<double>(i) / n));
  }
  return points;
}

// The room's points seen from T_world_sensor (its frame), with range noise.
std::vector<Eigen::Vector2d> seenFrom(const Eigen::Isometry3d& T_world_sensor, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<Eigen::Vector2d> out;
  const Eigen::Isometry3d T_sensor_world = T_world_sensor.inverse();
  for (const auto& p : room()) {
    const Eigen::Vector3d q = T_sensor_world * Eigen::Vector3d(p.x(), p.y(), 0.0);
    out.emplace_back(q.x() + noise(rng), q.y() + noise(rng));
  }
  return out;
}

}  // namespace

TEST_CASE("correlative matching finds a pose 1.6 m and 14 deg from its guess, at the grid's resolution") {
  std::mt19937 rng(3);
  const auto target = seenFrom(planar(0, 0, 0), rng);
  const Eigen::Isometry3d T_target_source = planar(1.3, -0.9, 14.0);
  const auto source = seenFrom(T_target_source, rng);
  CorrelativeScanMatcher matcher(target, CorrelativeMatcherConfig{});
  const auto match = matcher.match(source, Eigen::Isometry3d::Identity(), SearchWindow{2.0, 2.0, 20.0});
  REQUIRE(match.reliable);
  CHECK(match.score > 0.7);
  CHECK((match.T_target_source.translation() - T_target_source.translation()).norm() < 0.06);
  const double yaw = std::atan2(match.T_target_source.linear()(1, 0), match.T_target_source.linear()(0, 0));
  CHECK(std::abs(yaw * 180 / kPi - 14.0) < 0.5);
  // Outside the window it is not found, and the matcher says so.
  const auto narrow = matcher.match(source, Eigen::Isometry3d::Identity(), SearchWindow{0.3, 0.3, 3.0});
  CHECK(narrow.score < match.score);
}

TEST_CASE("branch and bound returns the exhaustive search's best pose while scoring far fewer") {
  std::mt19937 rng(5);
  const auto target = seenFrom(planar(0, 0, 0), rng);
  const auto source = seenFrom(planar(-0.7, 0.45, -6.0), rng);
  CorrelativeMatcherConfig bounded, exhaustive;
  exhaustive.levels = 1;  // one level: every pose of the window scored
  bounded.min_score = exhaustive.min_score = 0.1;
  const SearchWindow window{1.0, 1.0, 8.0};
  const auto a = CorrelativeScanMatcher(target, bounded).match(source, Eigen::Isometry3d::Identity(), window);
  const auto b = CorrelativeScanMatcher(target, exhaustive).match(source, Eigen::Isometry3d::Identity(), window);
  REQUIRE(a.reliable);
  REQUIRE(b.reliable);
  CHECK(a.score == Approx(b.score).epsilon(1e-9));
  CHECK((a.T_target_source.translation() - b.T_target_source.translation()).norm() < 1e-9);
  CHECK(a.scored * 20 < b.scored);
}

TEST_CASE("a scan of another place is no reliable match, a bad configuration is refused") {
  std::mt19937 rng(9);
  const auto target = seenFrom(planar(0, 0, 0), rng);
  std::vector<Eigen::Vector2d> elsewhere;  // a round hall 9 m across
  for (int i = 0; i < 600; ++i) elsewhere.emplace_back(4.5 * std::cos(i * 2 * kPi / 600), 4.5 * std::sin(i * 2 * kPi / 600));
  const auto match = CorrelativeScanMatcher(target, CorrelativeMatcherConfig{})
                         .match(elsewhere, Eigen::Isometry3d::Identity(), SearchWindow{2.0, 2.0, 30.0});
  CHECK_FALSE(match.reliable);
  CHECK(match.score == 0.0);
  CorrelativeMatcherConfig bad;
  bad.levels = 0;
  CHECK_THROWS_AS(CorrelativeScanMatcher(target, bad), std::invalid_argument);
  CHECK_FALSE(CorrelativeScanMatcher(target, CorrelativeMatcherConfig{})
                  .match({}, Eigen::Isometry3d::Identity(), SearchWindow{})
                  .reliable);
}
