#pragma once
// A simulated 2D laser robot with known truth, written as a CARMEN log: a
// corridor loop around a block, with door recesses and pillars so that no
// stretch is featureless, driven once around at 0.5 m/s. ODOM lines at 10 Hz
// carry odometry with a scale error and a yaw drift; FLASER lines at 5 Hz carry
// 181 beams over 180 deg with range noise, the laser 0.1 m ahead of the robot.
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <vector>

namespace tslam::test::planar {

struct Segment {
  Eigen::Vector2d a, b;
};

struct Pose2d {
  double t = 0, x = 0, y = 0, theta = 0;
};

inline void addBox(std::vector<Segment>& walls, double x0, double y0, double x1, double y1) {
  walls.push_back({{x0, y0}, {x1, y0}});
  walls.push_back({{x1, y0}, {x1, y1}});
  walls.push_back({{x1, y1}, {x0, y1}});
  walls.push_back({{x0, y1}, {x0, y0}});
}

// Outer walls 16 x 10 m, the block inside 12 x 6 m: a 2 m corridor loop.
// With open_doorways two 1 m gaps in the outer wall look out into nothing
// (beams through them get no return).
inline std::vector<Segment> corridorLoop(bool open_doorways = false) {
  std::vector<Segment> walls;
  if (open_doorways) {
    walls.push_back({{-8, -5}, {8, -5}});
    walls.push_back({{8, -5}, {8, 5}});
    walls.push_back({{8, 5}, {0.5, 5}});  // gap x in [-0.5, 0.5] at the top
    walls.push_back({{-0.5, 5}, {-8, 5}});
    walls.push_back({{-8, 5}, {-8, 0.5}});  // gap y in [-0.5, 0.5] on the left
    walls.push_back({{-8, -0.5}, {-8, -5}});
  } else {
    addBox(walls, -8, -5, 8, 5);
  }
  addBox(walls, -6, -3, 6, 3);
  // Pillars and recesses along the corridors.
  for (double x : {-5.0, -1.5, 2.5, 6.0}) addBox(walls, x, 4.6, x + 0.4, 5.0);
  for (double x : {-3.5, 0.5, 4.0}) addBox(walls, x, -5.0, x + 0.5, -4.5);
  for (double y : {-2.0, 1.5}) addBox(walls, 7.5, y, 8.0, y + 0.6);
  for (double y : {-1.0, 2.0}) addBox(walls, -8.0, y, -7.6, y + 0.4);
  addBox(walls, -2.0, 3.0, -1.2, 3.3);
  addBox(walls, 1.0, -3.3, 1.6, -3.0);
  return walls;
}

// Range of the first wall along the ray, or infinity.
inline double castRay(const std::vector<Segment>& walls, const Eigen::Vector2d& origin, double angle) {
  const Eigen::Vector2d d(std::cos(angle), std::sin(angle));
  double best = std::numeric_limits<double>::infinity();
  for (const auto& w : walls) {
    const Eigen::Vector2d e = w.b - w.a;
    const double denom = d.x() * e.y() - d.y() * e.x();
    if (std::abs(denom) < 1e-12) continue;
    const Eigen::Vector2d q = w.a - origin;
    const double t = (q.x() * e.y() - q.y() * e.x()) / denom;
    const double s = (q.x() * d.y() - q.y() * d.x()) / denom;
    if (t > 0 && s >= 0 && s <= 1) best = std::min(best, t);
  }
  return best;
}

// Along the loop's centreline (a 14 x 8 m rectangle) counter-clockwise at
// 0.5 m/s, turning on the spot at 0.5 rad/s in the corners, sampled at 100 Hz:
// `sides` sides (4: once around, 8: twice, 2: an L that never returns).
inline std::vector<Pose2d> loopTrajectory(int sides = 4) {
  std::vector<Pose2d> path;
  const double dt = 0.01, speed = 0.5, turn_rate = 0.5;
  Pose2d p{0.0, -7.0, -4.0, 0.0};
  path.push_back(p);
  for (int side = 0; side < sides; ++side) {
    const double length = side % 2 == 0 ? 14.0 : 8.0;
    for (double driven = 0; driven < length - 1e-9; driven += speed * dt) {
      p.t += dt;
      p.x += speed * dt * std::cos(p.theta);
      p.y += speed * dt * std::sin(p.theta);
      path.push_back(p);
    }
    const double target = p.theta + std::numbers::pi / 2;
    while (p.theta < target - 1e-9) {
      p.t += dt;
      p.theta = std::min(target, p.theta + turn_rate * dt);
      path.push_back(p);
    }
  }
  return path;
}

struct PlanarLog {
  std::string text;              // the CARMEN log
  std::vector<Pose2d> truth;     // the robot at every FLASER line, t = its logged stamp
  std::vector<Pose2d> odometry;  // the odometry there
  double t0 = 1000.0;            // log stamp of trajectory time 0
};

inline std::string number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6f", v);
  return buffer;
}

// The stamp a logger writes for a line at trajectory time t: t itself, or
// with burst_s > 0 the end of t's burst window plus 0.1 ms per line already
// written in it (a logger that buffers, as intel's does).
class LoggerClock {
 public:
  explicit LoggerClock(double burst_s) : burst_s_(burst_s) {}
  double stamp(double t) {
    if (burst_s_ <= 0) return t;
    const double window_end = (std::floor(t / burst_s_) + 1) * burst_s_;
    lines_in_window_ = window_end == window_end_ ? lines_in_window_ + 1 : 0;
    window_end_ = window_end;
    return window_end + 1e-4 * lines_in_window_;
  }

 private:
  double burst_s_;
  double window_end_ = -1;
  int lines_in_window_ = 0;
};

// The world and the odometry's errors.
struct PlanarWorld {
  int sides = 4;                // of the loop driven (loopTrajectory)
  bool open_doorways = false;   // gaps in the outer wall: beams into nothing
  double odometry_scale = 1.02;           // odometry distance / true distance
  double yaw_drift_deg_per_m = 1.5;       // odometry heading error per metre driven
  double max_range_m = 80.0;              // the laser's maximum range
  double no_return_m = 81.91;             // what it writes for nothing seen (a SICK LMS at 80 m)
};

inline PlanarLog simulateLog(std::uint32_t seed = 7, double laser_offset_m = 0.1, double burst_s = 0.0,
                             const PlanarWorld& world = {}) {
  const auto walls = corridorLoop(world.open_doorways);
  const auto path = loopTrajectory(world.sides);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  PlanarLog log;
  log.text = "# simulated corridor loop\nPARAM robot_frontlaser_offset " + number(laser_offset_m) + " nohost 0\n";
  Pose2d odom;  // starts where the log's odometry frame says: its own origin
  LoggerClock clock(burst_s);
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (i > 0) {  // odometry: 2 % long, 1.5 deg/m yaw drift (by default), small noise
      const Pose2d& a = path[i - 1];
      const Pose2d& b = path[i];
      const double c = std::cos(a.theta), s = std::sin(a.theta);
      const double dx = c * (b.x - a.x) + s * (b.y - a.y), dy = -s * (b.x - a.x) + c * (b.y - a.y);
      const double driven = std::hypot(dx, dy);
      const double dtheta = (b.theta - a.theta) * 1.01 +
                            driven * world.yaw_drift_deg_per_m * std::numbers::pi / 180 + n(rng) * 1e-4;
      const double fx = dx * world.odometry_scale + n(rng) * 1e-4, fy = dy;
      odom.x += std::cos(odom.theta) * fx - std::sin(odom.theta) * fy;
      odom.y += std::sin(odom.theta) * fx + std::cos(odom.theta) * fy;
      odom.theta += dtheta;
    }
    odom.t = path[i].t;
    const bool odometry_line = i % 10 == 0, laser_line = i % 20 == 5;
    if (!odometry_line && !laser_line) continue;
    const double logged = clock.stamp(log.t0 + path[i].t);
    const std::string stamp = number(logged);
    if (odometry_line)
      log.text += "ODOM " + number(odom.x) + " " + number(odom.y) + " " + number(odom.theta) + " 0.5 0 0 " + stamp +
                  " nohost " + stamp + "\n";
    if (laser_line) {
      const Pose2d& p = path[i];
      const Eigen::Vector2d laser(p.x + laser_offset_m * std::cos(p.theta), p.y + laser_offset_m * std::sin(p.theta));
      std::string line = "FLASER 181";
      for (int beam = 0; beam <= 180; ++beam) {
        const double angle = p.theta - std::numbers::pi / 2 + beam * std::numbers::pi / 180;
        const double range = castRay(walls, laser, angle);
        line += " " + number(std::isfinite(range) && range < world.max_range_m ? range + n(rng) * 0.01
                                                                                : world.no_return_m);
      }
      const double lx = odom.x + laser_offset_m * std::cos(odom.theta),
                   ly = odom.y + laser_offset_m * std::sin(odom.theta);
      line += " " + number(lx) + " " + number(ly) + " " + number(odom.theta) + " " + number(odom.x) + " " +
              number(odom.y) + " " + number(odom.theta) + " " + stamp + " nohost " + stamp + "\n";
      log.text += line;
      log.truth.push_back(p);
      log.odometry.push_back(odom);
      log.truth.back().t = log.odometry.back().t = logged;
    }
  }
  return log;
}

}  // namespace tslam::test::planar
