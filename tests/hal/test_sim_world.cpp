// The simulated world's geometry and the ground-truth trajectory.
#include <catch2/catch.hpp>
#include <cmath>

#include "sim_test_config.hpp"
#include "tslam/hal/sim/simulator.hpp"

using namespace tslam::hal;
using namespace tslam::hal::sim;

namespace {

SimConfig geometryRing() {
  SimConfig c = tslam::test::smallRing();
  c.ring.wall_roughness_m = 0;
  c.ring.floor_height_amplitude_m = 0;
  c.ring.wide_area_count = 0;
  c.ring.gallery_count = 0;
  c.ring.featureless_stretch_count = 0;
  return c;
}

// A chainage in the middle of the first dipole of a half-cell, away from doors.
double quietChainage(const World& w) {
  for (double cell = 64; cell < w.referenceLength(); cell += 32) {
    const double s = cell + 4.0;
    bool clear = true;
    for (const Door& d : w.doors()) clear = clear && std::abs(d.chainage_m - s) > 12;
    for (const Monitor& m : w.monitors()) clear = clear && std::abs(m.chainage_m - s) > 1;
    if (clear) return s;
  }
  FAIL("no quiet chainage");
  return 0;
}

double rangeFrom(const World& w, double s, Eigen::Vector3d p_ref, Eigen::Vector3d d_ref) {
  const Eigen::Isometry3d T = w.T_world_reference(s);
  const auto hit = w.castRay(T * p_ref, T.linear() * d_ref.normalized(), 100.0);
  REQUIRE(hit);
  return hit->range_m;
}

}  // namespace

TEST_CASE("tunnel rays hit floor, crown, walls, trays and magnets at the right range", "[sim][geometry]") {
  const World w(geometryRing());
  const double s = quietChainage(w);
  CHECK(rangeFrom(w, s, {0, -0.3, 1.0}, {0, 0, -1}) == Approx(1.0).margin(1e-3));
  CHECK(rangeFrom(w, s, {0, 0, 1.0}, {0, 0, 1}) == Approx(2.0).margin(1e-3));     // crown at 3 m
  CHECK(rangeFrom(w, s, {0, 0, 1.8}, {0, 1, 0}) == Approx(2.0).margin(1e-3));     // inner wall above the magnets
  CHECK(rangeFrom(w, s, {0, 0, 0.2}, {0, -1, 0}) == Approx(2.0).margin(1e-3));    // outer wall below the trays
  CHECK(rangeFrom(w, s, {0, 0, 1.03}, {0, -1, 0}) == Approx(1.55).margin(1e-3));  // lowest cable tray
  CHECK(rangeFrom(w, s, {0, 0, 0.7}, {0, 1, 0}) == Approx(1.15).margin(1e-3));    // dipole's side face
  const auto hit = w.castRay(w.T_world_reference(s) * Eigen::Vector3d(0, 0, 0.7),
                             w.T_world_reference(s).linear() * Eigen::Vector3d::UnitY(), 100.0);
  CHECK(hit->material == Material::magnet);
  // An arch ray at 45 degrees meets the arch circle (centre z 0.5, radius 2.5).
  const double r45 = rangeFrom(w, s, {0, 0, 0.5}, {0, 1, 1});
  CHECK(r45 == Approx(2.5).margin(1e-3));
}

TEST_CASE("a section door stops rays on its wall and lets them through its opening", "[sim][geometry]") {
  const World w(geometryRing());
  REQUIRE(w.doors().size() >= 3);
  for (const Door& d : w.doors()) {
    const Eigen::Isometry3d& T = d.T_world_door;
    const Eigen::Vector3d along = T.linear() * Eigen::Vector3d::UnitX();
    const auto wall = w.castRay(T * Eigen::Vector3d(-6, 0, 2.6), along, 100);
    REQUIRE(wall);
    CHECK(wall->range_m == Approx(6 - 0.5 * d.wall_thickness_m).margin(2e-3));
    CHECK(wall->material == Material::door_wall);
    const auto through = w.castRay(T * Eigen::Vector3d(-6, 0, 1.0), along, 100);
    CHECK((!through || through->range_m > 6.5));
    const auto jamb = w.castRay(T * Eigen::Vector3d(-6, 0.5 * d.opening_width_m + 0.05, 1.0), along, 100);
    REQUIRE(jamb);
    CHECK(jamb->material == Material::door_frame);
    CHECK(jamb->range_m == Approx(6 - 0.5 * d.wall_thickness_m - 0.05).margin(2e-3));
    CHECK(w.chainage(T.translation()) == Approx(d.chainage_m).margin(0.01));
  }
}

TEST_CASE("chainage inverts the reference frame all around the ring", "[sim][geometry]") {
  const World w(geometryRing());
  for (double s = 0.5; s < w.referenceLength(); s += 37.3) {
    CHECK(w.chainage(w.T_world_reference(s) * Eigen::Vector3d(0, 1.2, 0.5)) == Approx(s).margin(1e-6));
    // Ray casting anywhere goes through the index, not the whole tunnel.
    CHECK(rangeFrom(w, s, {0, -0.3, 1.0}, {0, 0, -1}) <= 1.0 + 1e-3);
  }
  CHECK(w.referenceClosed());
  CHECK(w.chainage(w.T_world_reference(w.referenceLength() - 0.01).translation()) ==
        Approx(w.referenceLength() - 0.01).margin(1e-6));
}

TEST_CASE("galleries and wide areas open the outer wall", "[sim][geometry]") {
  SimConfig c = geometryRing();
  c.ring.gallery_count = 1;
  c.ring.wide_area_count = 1;
  const World w(c);
  int seen = 0;
  for (const Stretch& st : w.stretches()) {
    const double mid = 0.5 * (st.begin_m + st.end_m);
    if (st.kind == "gallery") {
      CHECK(rangeFrom(w, mid, {0, 0, 1.0 - 0.4}, {0, -1, 0}) == Approx(2.0 + c.ring.gallery_depth_m).margin(0.02));
      ++seen;
    }
    if (st.kind == "wide_area") {
      CHECK(rangeFrom(w, mid, {0, 0, 0.2}, {0, -1, 0}) == Approx(2.0 + c.ring.wide_area_extra_width_m).margin(0.01));
      // Looking along the axis out of the wide part: the step face at its end.
      const double into = rangeFrom(w, st.end_m - 3.0, {0, -3.5, 0.2}, {1, 0, 0});
      CHECK(into > 2.95);  // the wide part ends with the segment holding its end
      CHECK(into < 5.3);
      ++seen;
    }
  }
  CHECK(seen == 2);
}

TEST_CASE("room and city worlds", "[sim][geometry]") {
  SimConfig room = tslam::test::smallRing();
  room.world = "room";
  const World r(room);
  CHECK(r.castRay({2.5, 2.5, 1.0}, {1, 0, 0}, 100)->range_m == Approx(2.5));
  CHECK(r.castRay({2.5, 2.5, 1.0}, {0, 0, 1}, 100)->range_m == Approx(1.5));
  CHECK(r.castRay({2.5, 2.5, 1.0}, {0, 0, -1}, 100)->material == Material::floor);
  CHECK(r.castRay({4.0, 0.5, 0.5}, {1, 0, 0}, 100)->material == Material::furniture);
  CHECK((r.T_world_reference(0).translation() - r.T_world_reference(r.referenceLength() - 1e-9).translation()).norm() <
        1e-6);
  SimConfig city = room;
  city.world = "city";
  const World cw(city);
  CHECK(cw.castRay({60, 52, 1.0}, {0, 0, -1}, 100)->material == Material::ground);
  CHECK_FALSE(cw.castRay({60, 52, 1.0}, {0, 0, 1}, 100));
  CHECK(cw.castRay({60, 52, 1.0}, {0, 1, 0}, 100)->material == Material::building);
}

TEST_CASE("trajectory: lane, cruise speed, stops, and doors crossed at the opening's centre", "[sim][trajectory]") {
  SimConfig c = tslam::test::smallRing();
  c.duration_s = 200;
  c.trajectory.stop_interval_s = 40;
  const World w(c);
  const Trajectory traj(w, c);
  bool stopped = false;
  double max_speed = 0;
  for (double t = 0; t < c.duration_s; t += 0.1) {
    max_speed = std::max(max_speed, traj.speed(timeFromSeconds(t)));
    stopped = stopped || (t > 5 && traj.speed(timeFromSeconds(t)) == 0.0);
  }
  CHECK(max_speed == Approx(1.5));
  CHECK(stopped);
  // Speed integrates to distance; the pose follows the route.
  const Time a = timeFromSeconds(50), b = timeFromSeconds(50.005);
  const double ds = traj.routeDistance(b) - traj.routeDistance(a);
  CHECK((traj.T_world_robot(b).translation() - traj.T_world_robot(a).translation()).norm() ==
        Approx(ds).epsilon(0.02).margin(1e-6));
  int crossed = 0;
  for (const Door& d : w.doors())
    for (double t = 0; t < c.duration_s; t += 0.02) {
      const Eigen::Vector3d p_door = d.T_world_door.inverse() * traj.T_world_robot(timeFromSeconds(t)).translation();
      if (std::abs(p_door.x()) < 0.02 && std::abs(p_door.y()) < 3) {
        CHECK(std::abs(p_door.y()) < 0.05);
        ++crossed;
        break;
      }
    }
  CHECK(crossed >= 1);
}
