// The robot's ground-truth motion: a speed profile along the route (starts,
// cruise, stops) and a smooth lateral wander around the lane, damped to the
// lane's centre at section doors. Everything is analytic in time.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "random.hpp"
#include "tslam/hal/sim/simulator.hpp"
#include "world_impl.hpp"

namespace tslam::hal::sim {

namespace {

struct Phase {
  double t0 = 0, s0 = 0, v0 = 0, a = 0;
};

struct WanderTerm {
  double amplitude = 0, wavelength = 1, phase = 0;
};

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3 - 2 * x);
}

}  // namespace

struct Trajectory::Impl {
  const World::Impl* world = nullptr;
  std::vector<Phase> phases;
  double end_time = 0;
  double lane = 0;
  std::vector<WanderTerm> wander;
  std::vector<double> doors;

  // Cruise/stop phases of constant acceleration until `duration`.
  void buildSpeedProfile(const SimConfig& c, double cruise, double s_start) {
    const TrajectoryConfig& tc = c.trajectory;
    Rng rng(hashKey(c.seed, 0x7247));
    const double ramp = cruise / tc.acceleration_m_s2;
    double t = 0, s = s_start;
    auto add = [&](double v0, double a, double length) {
      phases.push_back({t, s, v0, a});
      s += v0 * length + 0.5 * a * length * length;
      t += length;
    };
    while (t <= c.duration_s + 1) {
      add(0, tc.acceleration_m_s2, ramp);
      const double cruise_time =
          tc.stop_interval_s > 0 ? -tc.stop_interval_s * std::log(1 - rng.uniform()) : 2 * c.duration_s + 10;
      add(cruise, 0, cruise_time);
      add(cruise, -tc.acceleration_m_s2, ramp);
      add(0, 0, tc.stop_duration_s * rng.uniform(0.5, 1.5));
    }
  }

  const Phase& phaseAt(double t) const {
    auto it = std::upper_bound(phases.begin(), phases.end(), t, [](double v, const Phase& p) { return v < p.t0; });
    return it == phases.begin() ? phases.front() : *std::prev(it);
  }
  double distance(double t) const {
    const Phase& p = phaseAt(t);
    const double dt = t - p.t0;
    return p.s0 + p.v0 * dt + 0.5 * p.a * dt * dt;
  }
  double speed(double t) const {
    const Phase& p = phaseAt(t);
    return std::max(0.0, p.v0 + p.a * (t - p.t0));
  }

  double lateral(double s) const {
    double y = 0;
    for (const WanderTerm& w : wander) y += w.amplitude * std::sin(2 * std::numbers::pi * s / w.wavelength + w.phase);
    if (!doors.empty()) {
      const double length = world->line.length();
      double nearest = 1e9;
      for (double d : doors) {
        double gap = std::abs(world->line.wrap(s) - d);
        if (world->line.closed()) gap = std::min(gap, length - gap);
        nearest = std::min(nearest, gap);
      }
      y *= smoothstep((nearest - 4.0) / 12.0);
    }
    return lane + y;
  }

  Eigen::Vector3d routePoint(double s) const { return world->line.frame(s) * Eigen::Vector3d(0, lateral(s), 0); }

  Eigen::Isometry3d pose(double t) const {
    const double s = distance(t);
    constexpr double h = 0.05;
    const Eigen::Vector3d ahead = routePoint(s + h) - routePoint(s - h);
    const double yaw = std::atan2(ahead.y(), ahead.x());
    const double pitch = std::atan(world->line.heightSlope(world->line.wrap(s)));
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = routePoint(s);
    T.linear() =
        (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitY()))
            .toRotationMatrix();
    return T;
  }
};

Trajectory::Trajectory(const World& world, const SimConfig& c) : impl_(std::make_unique<Impl>()) {
  impl_->world = &world.impl();
  impl_->end_time = c.duration_s;
  double cruise = c.trajectory.speed_m_s;
  if (world.kind() == WorldKind::room) cruise = c.room.speed_m_s;
  const double start = world.kind() == WorldKind::ring ? c.trajectory.start_chainage_m : 0.0;
  impl_->buildSpeedProfile(c, cruise, start);
  if (world.kind() == WorldKind::ring) {
    impl_->lane = c.ring.path_lateral_offset_m;
    Rng rng(hashKey(c.seed, 0x3A4D));
    const double weights[] = {0.5, 0.3, 0.2};
    const double wavelengths[] = {23.0, 41.0, 67.0};
    for (int i = 0; i < 3; ++i)
      impl_->wander.push_back(
          {c.trajectory.lateral_wander_m * weights[i], wavelengths[i], rng.uniform(0, 2 * std::numbers::pi)});
    for (const Door& d : world.doors()) impl_->doors.push_back(d.chainage_m);
  }
}
Trajectory::~Trajectory() = default;
Trajectory::Trajectory(Trajectory&&) noexcept = default;
Trajectory& Trajectory::operator=(Trajectory&&) noexcept = default;

Eigen::Isometry3d Trajectory::T_world_robot(Time t) const { return impl_->pose(toSeconds(t)); }
double Trajectory::routeDistance(Time t) const { return impl_->distance(toSeconds(t)); }
double Trajectory::speed(Time t) const { return impl_->speed(toSeconds(t)); }
Time Trajectory::endTime() const noexcept { return timeFromSeconds(impl_->end_time); }

}  // namespace tslam::hal::sim
