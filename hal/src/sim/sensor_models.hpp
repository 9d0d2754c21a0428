#pragma once
// The sensor models of the simulator, shared by the streams and by the
// direct calls of Simulator (castFiringSequence, renderCamera).
#include <Eigen/Geometry>
#include <array>
#include <cstdint>

#include "tslam/hal/messages.hpp"
#include "tslam/hal/sim/simulator.hpp"
#include "world_impl.hpp"

namespace tslam::hal::sim {

// Stream keys of the keyed random generators.
enum StreamKey : std::uint64_t {
  kKeyLidar = 0x11D,
  kKeyCamera = 0xCA3,
  kKeyEncoders = 0xE1C,
  kKeyImu = 0x13A,
  kKeyRadiation = 0x4AD
};

struct SensorContext {
  const SimConfig* config = nullptr;
  const World::Impl* world = nullptr;
  const World* world_public = nullptr;
  const Trajectory* trajectory = nullptr;
  Eigen::Isometry3d T_robot_lidar, T_robot_camera, T_robot_imu;
  CameraIntrinsics intrinsics;
};

// VLP-16 firing sequence n (t = n * 55.296 us), lasers 0..15.
void castSequence(const SensorContext& ctx, std::uint64_t n, std::array<LidarFiring, 16>& out, int& segment_hint);
RgbdFrame renderFrame(const SensorContext& ctx, Time t, std::uint64_t frame_index);
CameraIntrinsics makeIntrinsics(const CameraSimConfig& c);
// Colour of a surface point (texture x material), before shading.
Eigen::Vector3d surfaceColour(const RayHit& hit, std::uint64_t seed);
std::uint8_t reflectivityOf(Material m, double cos_incidence);

}  // namespace tslam::hal::sim
