#pragma once
// Configuration of the simulated world, robot and sensors (the `sim`
// backend). Plain structs with documented in-class defaults; app/ maps them
// to the `sim` section of the YAML file. Angles in configuration are in
// degrees where the name says `_deg`, everything else is SI.
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

namespace tslam::hal::sim {

// A sensor mounting: translation and roll/pitch/yaw (Z-Y-X, degrees) of the
// sensor frame in the robot frame, i.e. T_robot_sensor.
struct MountConfig {
  std::vector<double> xyz_m{0.0, 0.0, 0.0};
  std::vector<double> rpy_deg{0.0, 0.0, 0.0};
};
// T_robot_sensor of a mounting; throws std::invalid_argument if a vector
// does not have exactly 3 entries.
Eigen::Isometry3d toIsometry(const MountConfig& mount);

// The reference world: an accelerator ring tunnel (SPS-like).
struct RingConfig {
  double circumference_m = 6911.0;        // length of the reference line (tunnel axis)
  int straight_sections = 6;              // the ring is N arcs joined by N straights
  double straight_length_m = 50.0;        // length of each straight section
  double width_m = 4.0;                   // wall to wall
  double wall_height_m = 2.0;             // where the vertical walls meet the arch
  double crown_height_m = 3.0;            // arch height at the tunnel centre
  double wall_roughness_m = 0.01;         // amplitude of the concrete's irregularity
  double floor_height_amplitude_m = 1.5;  // floor height varies as a sine along the ring
  int floor_height_periods = 2;           // periods of that sine per turn (0: flat)
  double half_cell_m = 32.0;              // period of the magnet lattice
  double dipole_length_m = 6.26;          // 4 dipoles per half-cell
  double quadrupole_length_m = 3.0;       // 1 quadrupole per half-cell
  double door_spacing_m = 400.0;          // mean distance between section doors (0: no doors)
  double door_spacing_jitter_m = 80.0;    // doors placed at spacing +- uniform jitter
  double door_opening_width_m = 2.0;
  double door_opening_height_m = 2.3;
  double monitor_spacing_m = 150.0;  // mean spacing of fixed radiation monitors (irregular)
  int faulty_monitors = 3;           // how many monitors are faulty, drawn at random
  // Their kinds, in turn (comma-separated: stuck, miscalibrated, dead, drifting, misplaced).
  std::string monitor_fault_kinds = "stuck,miscalibrated,dead";
  int gallery_count = 4;             // lateral galleries branching off the outer wall
  double gallery_width_m = 3.0;
  double gallery_depth_m = 12.0;
  int wide_area_count = 3;  // stretches where the tunnel widens
  double wide_area_length_m = 30.0;
  double wide_area_extra_width_m = 3.0;
  int featureless_stretch_count = 2;  // stretches without magnets (only walls, trays, pipe)
  double featureless_stretch_length_m = 300.0;
  int texture_poor_stretch_count = 3;  // stretches of plain painted walls (few image features)
  double texture_poor_stretch_length_m = 150.0;
  double path_lateral_offset_m = -0.3;  // nominal robot lane, left of the axis is positive
};

// The 25 m^2 test: a 5 m x 5 m room with furniture-like boxes.
struct RoomConfig {
  double size_m = 5.0;
  double height_m = 2.5;
  double speed_m_s = 0.4;  // the robot's cruise speed in the room (tight turns)
};

// A street grid with buildings.
struct CityConfig {
  int blocks = 4;  // blocks per side of the square grid
  double block_size_m = 40.0;
  double street_width_m = 12.0;
  double min_building_height_m = 6.0;
  double max_building_height_m = 30.0;
  double corner_radius_m = 6.0;  // the route's turns at street corners
};

struct TrajectoryConfig {
  double speed_m_s = 1.5;              // cruise speed along the route
  double acceleration_m_s2 = 0.4;      // for starts and stops
  double lateral_wander_m = 0.2;       // amplitude of the wander around the lane (tunnel)
  double stop_interval_s = 120.0;      // mean time between stops (0: never stops)
  double stop_duration_s = 6.0;        // mean length of a stop
  double start_chainage_m = 10.0;      // where the robot starts along the route
  double groundtruth_rate_hz = 200.0;  // rate of the exported ground-truth trajectory
};

struct PlatformConfig {
  std::string kind = "mecanum";  // mecanum (4 wheels) | differential (2 wheels)
  double wheel_radius_m = 0.1;
  double track_width_m = 0.5;  // distance between left and right wheels
  double wheelbase_m = 0.5;    // distance between front and rear axles (mecanum)
};

struct LidarSimConfig {
  bool enabled = true;
  std::string output = "scans";  // scans | packets | both (LidarScan and/or raw LidarPacket)
  double rotation_hz = 10.0;     // 5..20 like the VLP-16
  double max_range_m = 100.0;
  double min_range_m = 0.4;
  double range_noise_m = 0.03;             // standard deviation of the range error
  double dropout_probability = 0.002;      // random missing returns
  double grazing_cos_full_dropout = 0.08;  // |cos incidence| below this: never returns
  double grazing_cos_start = 0.25;         // below this the dropout probability ramps up to 1
};

struct CameraSimConfig {
  bool enabled = true;
  double rate_hz = 10.0;
  int width = 320;
  int height = 240;
  double horizontal_fov_deg = 65.0;  // D415 colour/depth aligned
  double min_depth_m = 0.3;
  double max_depth_m = 10.0;
  double depth_noise_coeff = 0.002;  // depth sigma = coeff * z^2 (metres)
  double pixel_noise = 2.0;          // grey-level noise per pixel (0..255 scale)
};

struct EncoderSimConfig {
  bool enabled = true;
  double rate_hz = 50.0;
  int ticks_per_revolution = 4096;   // at the wheel
  double scale_error_sigma = 0.005;  // per-wheel effective radius error (relative), drawn once
  double slip_episodes_per_km = 2.0;
  double slip_duration_s = 1.0;
  double slip_fraction = 0.2;  // a slipping wheel turns this much more than it rolls
  int can_node_base = 1;       // wheel i sends TPDO1 from CANopen node can_node_base + i
};

struct ImuSimConfig {
  bool enabled = true;
  double rate_hz = 200.0;
  // Consumer MEMS grade.
  double gyro_noise_density = 1.7e-4;       // rad/s/sqrt(Hz)
  double gyro_bias_random_walk = 2.0e-5;    // rad/s^2/sqrt(Hz)
  double gyro_initial_bias_sigma = 2.0e-3;  // rad/s
  double accel_noise_density = 2.0e-3;      // m/s^2/sqrt(Hz)
  double accel_bias_random_walk = 3.0e-4;   // m/s^3/sqrt(Hz)
  double accel_initial_bias_sigma = 0.03;   // m/s^2
  double gravity_m_s2 = 9.80665;
};

struct RadiationSimConfig {
  bool enabled = true;
  double probe_rate_hz = 1.0;  // one reading per interval of 1/rate
  double background_uSv_h = 0.05;
  double sensitivity_cps_per_uSv_h = 100.0;  // probe counts per second per uSv/h
  int source_count = 12;                     // point sources along the ring
  double max_source_uSv_h_at_1m = 40.0;      // strengths drawn uniformly in [0.1, 1] x this
  bool gpio_pulses = false;                  // also emit each count as GPIO rising/falling edges
  int gpio_line = 17;
  double monitor_miscalibration_factor = 2.5;  // a mis-calibrated monitor reads truth x or / this
  // A drifting monitor's sensitivity moved by a relative amount in [min, max], either way.
  double monitor_drift_min = 0.6;
  double monitor_drift_max = 0.9;
  // A misplaced monitor is listed this far (uniform in [min, max], either way) from where it is.
  double monitor_misplacement_min_m = 40.0;
  double monitor_misplacement_max_m = 120.0;
  // Monitors stand where the losses are: with this on, each has an activated
  // stretch (a HotSpot) centred within +- hot_spot_offset_m of it, its peak
  // log-uniform in [hot_spot_min_uSv_h, hot_spot_max_uSv_h].
  bool monitor_hot_spots = false;
  double hot_spot_min_uSv_h = 0.5;
  double hot_spot_max_uSv_h = 20.0;
  double hot_spot_sigma_m = 12.0;
  double hot_spot_offset_m = 3.0;
};

struct SimConfig {
  std::string world = "ring";  // ring | room | city
  double duration_s = 60.0;
  std::uint64_t seed = 1;
  double real_time_factor = 0.0;  // 0: as fast as possible; 1: paced to real time
  RingConfig ring;
  RoomConfig room;
  CityConfig city;
  TrajectoryConfig trajectory;
  PlatformConfig platform;
  LidarSimConfig lidar;
  CameraSimConfig camera;
  EncoderSimConfig encoders;
  ImuSimConfig imu;
  RadiationSimConfig radiation;
  MountConfig lidar_mount{{0.25, 0.0, 0.75}, {0.0, 0.0, -90.0}};     // VLP-16 y axis looks forward
  MountConfig camera_mount{{0.35, 0.0, 0.55}, {-90.0, 0.0, -90.0}};  // optical frame: z forward, y down
  MountConfig imu_mount{{0.0, 0.05, 0.3}, {0.0, 0.0, 0.0}};
};

// Throws std::invalid_argument naming the field when a value is unusable
// (e.g. an arch higher than half the width, a zero rate).
void validate(const SimConfig& config);

}  // namespace tslam::hal::sim
