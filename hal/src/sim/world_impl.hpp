#pragma once
// Inside the World: the primitives and the spatial index. The tunnel is a
// chain of short straight segments (chords of the reference line) joined by
// mitre planes; each segment holds its cross-section profile and the
// primitives that overlap it, expressed in its own frame, so a ray visits
// only the few segments it passes through.
#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "reference_line.hpp"
#include "tslam/hal/sim/world.hpp"

namespace tslam::hal::sim {

// Axis-aligned box in a segment's (or the world's) frame.
struct Box {
  Eigen::Vector3d lo, hi;
  Material material;
  std::uint32_t id;
};

// Infinite cylinder along the local x axis (a pipe), clipped by the segment.
struct PipeX {
  double y, z, radius;
  Material material;
  std::uint32_t id;
};

// Cross-section: floor z >= 0, walls yr <= y <= yl, inside the arch circle.
struct Profile {
  double yl = 2, yr = -2, wall_h = 2, crown = 3;
  double yc = 0, zc = 0.5, radius = 2.5;
  void updateArch();
};

struct DoorSlab {
  double x = 0, half_thickness = 0.15, y0 = 0, y1 = 0, z1 = 0;
  std::uint32_t id = 0;
};

struct Gallery {
  Eigen::Matrix3d R_local_world = Eigen::Matrix3d::Identity();
  Eigen::Vector3d origin_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d lo, hi;  // interior, local frame; mouth at y = hi.y
  std::uint32_t id = 0;
};

struct Segment {
  Eigen::Matrix3d R_local_world = Eigen::Matrix3d::Identity();    // rows: local axes in world
  Eigen::Vector3d origin_world = Eigen::Vector3d::Zero();         // knot on the reference line
  Eigen::Vector3d mitre_normal_world = Eigen::Vector3d::UnitX();  // plane at the segment start
  double s0 = 0, chord = 0, arc_per_chord = 1;
  Profile profile;
  std::uint32_t box_begin = 0, box_end = 0, pipe_begin = 0, pipe_end = 0;
  int door = -1;
  int gallery = -1;
  bool texture_poor = false;
};

struct World::Impl {
  WorldKind kind = WorldKind::ring;
  std::uint64_t seed = 1;
  ReferenceLine line{Eigen::Vector2d::Zero(), 0.0};
  double roughness_m = 0;
  // Tunnel.
  std::vector<Segment> segments;
  std::vector<Box> segment_boxes;
  std::vector<PipeX> segment_pipes;
  std::vector<DoorSlab> door_slabs;
  std::vector<Gallery> galleries;
  // Room and city: world-frame boxes, an optional enclosure, an optional ground.
  std::vector<Box> world_boxes;
  std::optional<Box> enclosure;
  bool ground_plane = false;

  std::vector<Door> doors;
  std::vector<Monitor> monitors;
  std::vector<RadiationSource> sources;
  std::vector<HotSpot> hot_spots;
  std::vector<Stretch> stretches;
  double background_uSv_h = 0;

  // The segment containing p, searched from `hint` (or from the chainage).
  int locate(const Eigen::Vector3d& p, int hint) const;
  // Ray cast; `segment_hint` is updated to the origin's segment (tunnel only).
  std::optional<RayHit> cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_range,
                             int& segment_hint) const;
  std::optional<RayHit> castTunnel(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_range,
                                   int& segment_hint) const;
  std::optional<RayHit> castOpen(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_range) const;
  int segmentAtChainage(double s) const;
  double roughness(double u, double v) const;
};

}  // namespace tslam::hal::sim
