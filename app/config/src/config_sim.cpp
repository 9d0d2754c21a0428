// The `sim` section: the simulated world, robot and sensors.
#include "tslam/app/config.hpp"

namespace tslam::app {

namespace sim = tslam::hal::sim;

namespace {

void describe(ConfigVisitor& v, sim::RingConfig& c) {
  v.field("circumference_m", c.circumference_m, "length of the tunnel axis around the ring", Range::atLeast(100));
  v.field("straight_sections", c.straight_sections, "the ring is N arcs joined by N straight sections",
          Range::between(1, 64));
  v.field("straight_length_m", c.straight_length_m, "length of each straight section", Range::atLeast(0));
  v.field("width_m", c.width_m, "corridor width, wall to wall", Range::between(2, 20));
  v.field("wall_height_m", c.wall_height_m, "height where the vertical walls meet the arch", Range::between(1, 10));
  v.field("crown_height_m", c.crown_height_m, "arch height at the centre (rise <= half the width)",
          Range::between(1, 15));
  v.field("wall_roughness_m", c.wall_roughness_m, "amplitude of the concrete's irregularity", Range::between(0, 0.1));
  v.field("floor_height_amplitude_m", c.floor_height_amplitude_m, "amplitude of the floor height sine along the ring",
          Range::between(0, 20));
  v.field("floor_height_periods", c.floor_height_periods, "periods of the floor height sine per turn (0: flat)",
          Range::between(0, 20));
  v.field("half_cell_m", c.half_cell_m, "period of the magnet lattice", Range::between(15, 200));
  v.field("dipole_length_m", c.dipole_length_m, "length of each of the 4 dipoles of a half-cell",
          Range::between(1, 20));
  v.field("quadrupole_length_m", c.quadrupole_length_m, "length of the quadrupole of a half-cell",
          Range::between(0.5, 10));
  v.field("door_spacing_m", c.door_spacing_m, "mean distance between section doors (0: no doors)", Range::atLeast(0));
  v.field("door_spacing_jitter_m", c.door_spacing_jitter_m, "doors at spacing +- a uniform jitter of this much",
          Range::atLeast(0));
  v.field("door_opening_width_m", c.door_opening_width_m, "width of the opening the robot drives through",
          Range::between(1, 4));
  v.field("door_opening_height_m", c.door_opening_height_m, "height of the door opening", Range::between(1.5, 3));
  v.field("monitor_spacing_m", c.monitor_spacing_m, "mean spacing of fixed radiation monitors (irregular)",
          Range::atLeast(5));
  v.field("faulty_monitors", c.faulty_monitors, "how many monitors are faulty (chosen at random)", Range::atLeast(0));
  v.field("monitor_fault_kinds", c.monitor_fault_kinds,
          "the faulty monitors' kinds in turn, comma-separated: stuck, miscalibrated, dead, drifting, misplaced");
  v.field("gallery_count", c.gallery_count, "lateral galleries off the outer wall", Range::atLeast(0));
  v.field("gallery_width_m", c.gallery_width_m, "width of a gallery's mouth", Range::between(1, 8));
  v.field("gallery_depth_m", c.gallery_depth_m, "depth of a gallery", Range::between(1, 100));
  v.field("wide_area_count", c.wide_area_count, "stretches where the tunnel widens", Range::atLeast(0));
  v.field("wide_area_length_m", c.wide_area_length_m, "length of a wide area", Range::between(4, 500));
  v.field("wide_area_extra_width_m", c.wide_area_extra_width_m, "extra width of a wide area (outer side)",
          Range::between(0.5, 20));
  v.field("featureless_stretch_count", c.featureless_stretch_count, "stretches without magnets", Range::atLeast(0));
  v.field("featureless_stretch_length_m", c.featureless_stretch_length_m, "length of a featureless stretch",
          Range::atLeast(10));
  v.field("texture_poor_stretch_count", c.texture_poor_stretch_count, "stretches of plain painted walls",
          Range::atLeast(0));
  v.field("texture_poor_stretch_length_m", c.texture_poor_stretch_length_m, "length of a texture-poor stretch",
          Range::atLeast(5));
  v.field("path_lateral_offset_m", c.path_lateral_offset_m, "robot lane relative to the axis (left positive)",
          Range::between(-1.5, 1.5));
}

void describe(ConfigVisitor& v, sim::RoomConfig& c) {
  v.field("size_m", c.size_m, "side of the square room", Range::between(4, 20));
  v.field("height_m", c.height_m, "ceiling height", Range::between(2, 10));
  v.field("speed_m_s", c.speed_m_s, "cruise speed in the room", Range::between(0.05, 2));
}

void describe(ConfigVisitor& v, sim::CityConfig& c) {
  v.field("blocks", c.blocks, "blocks per side of the square street grid", Range::between(2, 20));
  v.field("block_size_m", c.block_size_m, "side of a block", Range::between(10, 300));
  v.field("street_width_m", c.street_width_m, "street width between facades", Range::between(5, 60));
  v.field("min_building_height_m", c.min_building_height_m, "lowest building", Range::between(2, 300));
  v.field("max_building_height_m", c.max_building_height_m, "highest building", Range::between(2, 300));
  v.field("corner_radius_m", c.corner_radius_m, "radius of the route's turns at corners", Range::between(1, 30));
}

void describe(ConfigVisitor& v, sim::TrajectoryConfig& c) {
  v.field("speed_m_s", c.speed_m_s, "cruise speed along the route (tunnel and city)", Range::between(0.05, 10));
  v.field("acceleration_m_s2", c.acceleration_m_s2, "acceleration for starts and stops", Range::between(0.05, 5));
  v.field("lateral_wander_m", c.lateral_wander_m, "amplitude of the wander around the lane (tunnel)",
          Range::between(0, 1));
  v.field("stop_interval_s", c.stop_interval_s, "mean time between stops (0: never stops)", Range::atLeast(0));
  v.field("stop_duration_s", c.stop_duration_s, "mean length of a stop", Range::atLeast(0));
  v.field("start_chainage_m", c.start_chainage_m, "where the robot starts along the route", Range::atLeast(0));
  v.field("groundtruth_rate_hz", c.groundtruth_rate_hz, "rate of the exported ground truth (groundtruth.tum)",
          Range::between(1, 1000));
}

void describe(ConfigVisitor& v, sim::PlatformConfig& c) {
  v.choice("kind", c.kind, {"mecanum", "differential"}, "drive: mecanum (4 wheels) or differential (2 wheels)");
  v.field("wheel_radius_m", c.wheel_radius_m, "nominal wheel radius", Range::between(0.02, 1));
  v.field("track_width_m", c.track_width_m, "distance between left and right wheels", Range::between(0.1, 3));
  v.field("wheelbase_m", c.wheelbase_m, "distance between front and rear axles (mecanum)", Range::between(0.1, 3));
}

void describe(ConfigVisitor& v, sim::LidarSimConfig& c) {
  v.field("enabled", c.enabled, "simulate the VLP-16");
  v.choice("output", c.output, {"scans", "packets", "both"}, "serve decoded LidarScan, raw LidarPacket, or both");
  v.field("rotation_hz", c.rotation_hz, "rotation rate", Range::between(5, 20));
  v.field("max_range_m", c.max_range_m, "farthest return", Range::between(1, 130));
  v.field("min_range_m", c.min_range_m, "nearest return", Range::between(0, 5));
  v.field("range_noise_m", c.range_noise_m, "standard deviation of the range error", Range::between(0, 1));
  v.field("dropout_probability", c.dropout_probability, "probability of a random missing return", Range::between(0, 1));
  v.field("grazing_cos_full_dropout", c.grazing_cos_full_dropout, "|cos incidence| below which nothing returns",
          Range::between(0, 1));
  v.field("grazing_cos_start", c.grazing_cos_start, "|cos incidence| below which dropouts ramp up to certain",
          Range::between(0, 1));
}

void describe(ConfigVisitor& v, sim::CameraSimConfig& c) {
  v.field("enabled", c.enabled, "simulate the RGB-D camera");
  v.field("rate_hz", c.rate_hz, "frame rate", Range::between(0.1, 90));
  v.field("width", c.width, "image width (pixels)", Range::between(16, 1920));
  v.field("height", c.height, "image height (pixels)", Range::between(16, 1080));
  v.field("horizontal_fov_deg", c.horizontal_fov_deg, "horizontal field of view", Range::between(10, 150));
  v.field("min_depth_m", c.min_depth_m, "nearest valid depth", Range::between(0.05, 5));
  v.field("max_depth_m", c.max_depth_m, "farthest valid depth", Range::between(0.5, 60));
  v.field("depth_noise_coeff", c.depth_noise_coeff, "depth sigma = coeff * z^2 (1/m)", Range::between(0, 0.1));
  v.field("pixel_noise", c.pixel_noise, "grey-level noise per pixel (0..255)", Range::between(0, 50));
}

void describe(ConfigVisitor& v, sim::EncoderSimConfig& c) {
  v.field("enabled", c.enabled, "simulate the wheel encoders (CAN TPDO1 frames)");
  v.field("rate_hz", c.rate_hz, "sample rate", Range::between(1, 1000));
  v.field("ticks_per_revolution", c.ticks_per_revolution, "encoder ticks per wheel turn", Range::between(16, 1 << 24));
  v.field("scale_error_sigma", c.scale_error_sigma, "per-wheel radius error (relative sigma), drawn once",
          Range::between(0, 0.2));
  v.field("slip_episodes_per_km", c.slip_episodes_per_km, "mean wheel-slip episodes per km", Range::atLeast(0));
  v.field("slip_duration_s", c.slip_duration_s, "length of a slip episode", Range::between(0, 60));
  v.field("slip_fraction", c.slip_fraction, "a slipping wheel turns this much more than it rolls",
          Range::between(0, 5));
  v.field("can_node_base", c.can_node_base, "wheel i sends TPDO1 from node can_node_base + i", Range::between(1, 124));
}

void describe(ConfigVisitor& v, sim::ImuSimConfig& c) {
  v.field("enabled", c.enabled, "simulate the IMU (Xsens MTData2 bytes)");
  v.field("rate_hz", c.rate_hz, "sample rate", Range::between(10, 2000));
  v.field("gyro_noise_density", c.gyro_noise_density, "gyro white noise (rad/s/sqrt(Hz))", Range::atLeast(0));
  v.field("gyro_bias_random_walk", c.gyro_bias_random_walk, "gyro bias random walk (rad/s^2/sqrt(Hz))",
          Range::atLeast(0));
  v.field("gyro_initial_bias_sigma", c.gyro_initial_bias_sigma, "gyro bias at start, sigma (rad/s)", Range::atLeast(0));
  v.field("accel_noise_density", c.accel_noise_density, "accelerometer white noise (m/s^2/sqrt(Hz))",
          Range::atLeast(0));
  v.field("accel_bias_random_walk", c.accel_bias_random_walk, "accelerometer bias random walk (m/s^3/sqrt(Hz))",
          Range::atLeast(0));
  v.field("accel_initial_bias_sigma", c.accel_initial_bias_sigma, "accelerometer bias at start, sigma (m/s^2)",
          Range::atLeast(0));
  v.field("gravity_m_s2", c.gravity_m_s2, "local gravity", Range::between(9.7, 9.9));
}

void describe(ConfigVisitor& v, sim::RadiationSimConfig& c) {
  v.field("enabled", c.enabled, "simulate the radiation probe");
  v.field("probe_rate_hz", c.probe_rate_hz, "readings per second (each counts over 1/rate)", Range::between(0.1, 100));
  v.field("background_uSv_h", c.background_uSv_h, "background dose rate", Range::atLeast(0));
  v.field("sensitivity_cps_per_uSv_h", c.sensitivity_cps_per_uSv_h, "probe counts per second per uSv/h",
          Range::positive());
  v.field("source_count", c.source_count, "point sources along the route", Range::atLeast(0));
  v.field("max_source_uSv_h_at_1m", c.max_source_uSv_h_at_1m, "strongest source's dose rate at 1 m", Range::atLeast(0));
  v.field("gpio_pulses", c.gpio_pulses, "also emit every count as GPIO rising/falling edges");
  v.field("gpio_line", c.gpio_line, "GPIO line number of the probe pulses", Range::between(0, 1023));
  v.field("monitor_miscalibration_factor", c.monitor_miscalibration_factor,
          "a mis-calibrated monitor reads the truth times or divided by this", Range::atLeast(1));
  v.field("monitor_drift_min", c.monitor_drift_min, "a drifting monitor's relative sensitivity change, at least",
          Range::between(0, 10));
  v.field("monitor_drift_max", c.monitor_drift_max, "... and at most (either way, reading clipped at 0)",
          Range::between(0, 10));
  v.field("monitor_misplacement_min_m", c.monitor_misplacement_min_m,
          "a misplaced monitor is listed at least this far from where it is (along the tunnel)", Range::atLeast(0));
  v.field("monitor_misplacement_max_m", c.monitor_misplacement_max_m, "... and at most this far", Range::atLeast(0));
  v.field("monitor_hot_spots", c.monitor_hot_spots,
          "an activated stretch at each monitor (Gaussian along the tunnel, uniform across it)");
  v.field("hot_spot_min_uSv_h", c.hot_spot_min_uSv_h, "a hot spot's peak dose rate: log-uniform from this",
          Range::positive());
  v.field("hot_spot_max_uSv_h", c.hot_spot_max_uSv_h, "... to this", Range::positive());
  v.field("hot_spot_sigma_m", c.hot_spot_sigma_m, "a hot spot's standard deviation along the tunnel",
          Range::between(0.5, 1000));
  v.field("hot_spot_offset_m", c.hot_spot_offset_m, "a hot spot's centre within +- this of its monitor",
          Range::atLeast(0));
}

void describe(ConfigVisitor& v, sim::MountConfig& c) {
  v.field("xyz_m", c.xyz_m, 3, "position of the sensor in the robot frame");
  v.field("rpy_deg", c.rpy_deg, 3, "roll, pitch, yaw (Z-Y-X) of the sensor frame in the robot frame");
}

}  // namespace

void describe(ConfigVisitor& v, sim::SimConfig& c) {
  v.choice("world", c.world, {"ring", "room", "city"}, "which world: ring tunnel, 5 m room, or city streets");
  v.field("duration_s", c.duration_s, "seconds of simulated survey", Range::positive());
  v.field("seed", c.seed, "seed of the world and every sensor's noise: same seed, same bytes");
  v.field("real_time_factor", c.real_time_factor, "0: as fast as possible; 1: paced to real time", Range::atLeast(0));
  v.section("ring", "the ring tunnel (SPS-like)", [&] { describe(v, c.ring); });
  v.section("room", "the 5 m x 5 m room", [&] { describe(v, c.room); });
  v.section("city", "the street grid", [&] { describe(v, c.city); });
  v.section("trajectory", "the robot's motion", [&] { describe(v, c.trajectory); });
  v.section("platform", "the drive", [&] { describe(v, c.platform); });
  v.section("lidar", "VLP-16-like 3D LIDAR", [&] { describe(v, c.lidar); });
  v.section("camera", "D415-like RGB-D camera", [&] { describe(v, c.camera); });
  v.section("encoders", "wheel encoders", [&] { describe(v, c.encoders); });
  v.section("imu", "IMU", [&] { describe(v, c.imu); });
  v.section("radiation", "dose-rate field, probe and fixed monitors", [&] { describe(v, c.radiation); });
  v.section("lidar_mount", "T_robot_lidar", [&] { describe(v, c.lidar_mount); });
  v.section("camera_mount", "T_robot_camera", [&] { describe(v, c.camera_mount); });
  v.section("imu_mount", "T_robot_imu", [&] { describe(v, c.imu_mount); });
}

}  // namespace tslam::app
