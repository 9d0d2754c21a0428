#pragma once
// The simulator backend: a robot driving through a World, with every sensor
// stream (wheel encoders via CAN frames, IMU via Xsens MTData2 bytes, VLP-16
// via its UDP data packets, RGB-D, radiation probe, probe pulses on GPIO)
// served in stamp order as a MessageSource, plus the ground truth.
// Deterministic: the same config (including seed) gives the same messages.
#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <vector>

#include "tslam/hal/messages.hpp"
#include "tslam/hal/sim/sim_config.hpp"
#include "tslam/hal/sim/world.hpp"
#include "tslam/hal/source.hpp"
#include "tslam/hal/time.hpp"

namespace tslam::hal::sim {

// The ground-truth motion of the robot: analytic, evaluable at any time
// (so at any rate, >= 200 Hz included), from t = 0 to duration.
class Trajectory {
 public:
  Trajectory(const World& world, const SimConfig& config);
  ~Trajectory();
  Trajectory(Trajectory&&) noexcept;
  Trajectory& operator=(Trajectory&&) noexcept;

  Eigen::Isometry3d T_world_robot(Time t) const;
  // Chainage of the robot's route position (unwrapped: keeps growing on a ring).
  double routeDistance(Time t) const;
  // Robot speed along its route (m/s).
  double speed(Time t) const;
  Time endTime() const noexcept;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Where the sensor models are evaluated; exposed so tests and the benchmark
// can call one sensor without the stream machinery.
struct LidarFiring {
  Time stamp{};
  std::uint16_t laser = 0;    // VLP-16 laser id 0..15 (firing order)
  double azimuth_deg = 0.0;   // true azimuth at the firing, [0, 360)
  double range_m = 0.0;       // measured (noisy) range; 0: no return
  double true_range_m = 0.0;  // noiseless range; 0: nothing within max range
  std::uint8_t reflectivity = 0;
};

class Simulator final : public MessageSource {
 public:
  // Builds the world and trajectory; throws std::invalid_argument on a bad
  // configuration (the message names the field).
  explicit Simulator(const SimConfig& config);
  ~Simulator() override;

  std::optional<SensorMessage> next() override;
  std::vector<StreamHealth> health() const override;

  const SimConfig& config() const noexcept;
  const World& world() const noexcept;
  const Trajectory& trajectory() const noexcept;
  Eigen::Isometry3d T_world_robot(Time t) const;
  Time endTime() const noexcept;

  Eigen::Isometry3d T_robot_lidar() const;
  Eigen::Isometry3d T_robot_camera() const;
  Eigen::Isometry3d T_robot_imu() const;
  CameraIntrinsics cameraIntrinsics() const;

  // One VLP-16 firing sequence (16 lasers) starting at `sequence_index`
  // (t = index * 55.296 us); appends to `out`. Uses its own noise draws, so
  // it does not disturb the streams.
  void castFiringSequence(std::uint64_t sequence_index, std::vector<LidarFiring>& out) const;
  // A full RGB-D frame rendered at time t.
  RgbdFrame renderCamera(Time t) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace tslam::hal::sim
