#include "sensor_models.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "tslam/geometry/rotation.hpp"
#include "random.hpp"
#include "tslam/hal/codec/vlp16.hpp"

namespace tslam::hal::sim {

namespace vlp = tslam::hal::codec::vlp16;

namespace {

using geometry::degToRad;

// Value noise in [0, 1] on a lattice of `cell` metres, per surface.
double lattice(std::uint64_t seed, std::uint32_t surface, double u, double v, double cell) {
  const auto iu = static_cast<std::int64_t>(std::floor(u / cell)), iv = static_cast<std::int64_t>(std::floor(v / cell));
  const std::uint64_t h = hashKey(seed ^ surface, static_cast<std::uint64_t>(iu), static_cast<std::uint64_t>(iv));
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

Eigen::Vector3d baseColour(Material m) {
  switch (m) {
    case Material::concrete_wall: return {0.62, 0.61, 0.58};
    case Material::floor: return {0.45, 0.45, 0.47};
    case Material::painted_wall: return {0.85, 0.85, 0.82};
    case Material::magnet: return {0.15, 0.30, 0.75};
    case Material::support: return {0.35, 0.35, 0.35};
    case Material::tray: return {0.70, 0.72, 0.75};
    case Material::pipe: return {0.25, 0.55, 0.30};
    case Material::sign: return {0.95, 0.95, 0.95};
    case Material::monitor: return {0.95, 0.55, 0.10};
    case Material::door_wall: return {0.75, 0.70, 0.30};
    case Material::door_frame: return {0.20, 0.20, 0.20};
    case Material::furniture: return {0.55, 0.40, 0.25};
    case Material::building: return {0.70, 0.60, 0.55};
    case Material::ground: return {0.30, 0.30, 0.32};
  }
  return {0.5, 0.5, 0.5};
}

}  // namespace

Eigen::Vector3d surfaceColour(const RayHit& hit, std::uint64_t seed) {
  const Eigen::Vector3d base = baseColour(hit.material);
  const double u = hit.surface_uv.x(), v = hit.surface_uv.y();
  if (hit.material == Material::painted_wall) return base * (0.98 + 0.02 * lattice(seed, hit.surface_id, u, v, 0.5));
  // Blotchy concrete-like texture: fine speckle, medium patches, coarse stains.
  const double fine = lattice(seed, hit.surface_id, u, v, 0.03);
  const double medium = lattice(seed, hit.surface_id + 77, u, v, 0.12);
  const double coarse = lattice(seed, hit.surface_id + 991, u, v, 0.6);
  const double stain = lattice(seed, hit.surface_id + 4242, u, v, 0.25) > 0.93 ? 0.45 : 1.0;
  return base * stain * (0.55 + 0.35 * fine + 0.35 * medium + 0.25 * coarse) * 0.85;
}

std::uint8_t reflectivityOf(Material m, double cos_incidence) {
  if (m == Material::sign) return 230;  // retro-reflective: bright at any angle
  const double albedo = baseColour(m).mean();
  return static_cast<std::uint8_t>(std::clamp(100.0 * albedo * (0.3 + 0.7 * cos_incidence), 1.0, 100.0));
}

void castSequence(const SensorContext& ctx, std::uint64_t n, std::array<LidarFiring, 16>& out, int& segment_hint) {
  const LidarSimConfig& lc = ctx.config->lidar;
  const double t0 = static_cast<double>(n) * vlp::kSequenceSeconds;
  const Eigen::Isometry3d T_world_lidar = ctx.trajectory->T_world_robot(timeFromSeconds(t0)) * ctx.T_robot_lidar;
  const Eigen::Vector3d origin = T_world_lidar.translation();
  Rng rng = Rng::keyed(ctx.config->seed, kKeyLidar, n);
  for (std::size_t laser = 0; laser < vlp::kLasers; ++laser) {
    const double t = t0 + static_cast<double>(laser) * vlp::kLaserSeconds;
    LidarFiring& f = out[laser];
    f = LidarFiring{};
    f.stamp = timeFromSeconds(t);
    f.laser = static_cast<std::uint16_t>(laser);
    f.azimuth_deg = std::fmod(360.0 * lc.rotation_hz * t, 360.0);
    const double w = degToRad(vlp::laserElevationDeg(laser)), a = degToRad(f.azimuth_deg);
    const Eigen::Vector3d dir_lidar(std::cos(w) * std::sin(a), std::cos(w) * std::cos(a), std::sin(w));
    const Eigen::Vector3d dir = T_world_lidar.linear() * dir_lidar;
    const double noise = rng.normal(lc.range_noise_m), drop = rng.uniform();
    const std::optional<RayHit> hit = ctx.world->cast(origin, dir, lc.max_range_m, segment_hint);
    if (!hit) continue;
    f.true_range_m = hit->range_m;
    const double cos_incidence = std::abs(hit->normal_world.dot(dir));
    double p_drop = lc.dropout_probability;
    if (cos_incidence < lc.grazing_cos_start)
      p_drop = std::max(p_drop, (lc.grazing_cos_start - cos_incidence) /
                                    std::max(1e-9, lc.grazing_cos_start - lc.grazing_cos_full_dropout));
    if (drop < p_drop) continue;
    const double range = hit->range_m + noise;
    if (range < lc.min_range_m || range > lc.max_range_m) continue;
    f.range_m = range;
    f.reflectivity = reflectivityOf(hit->material, cos_incidence);
  }
}

CameraIntrinsics makeIntrinsics(const CameraSimConfig& c) {
  CameraIntrinsics k;
  k.width = c.width;
  k.height = c.height;
  k.fx = k.fy = 0.5 * c.width / std::tan(0.5 * degToRad(c.horizontal_fov_deg));
  k.cx = 0.5 * c.width - 0.5;
  k.cy = 0.5 * c.height - 0.5;
  k.depth_scale_m = 0.001;
  return k;
}

RgbdFrame renderFrame(const SensorContext& ctx, Time t, std::uint64_t frame_index) {
  const CameraSimConfig& cc = ctx.config->camera;
  const CameraIntrinsics& k = ctx.intrinsics;
  RgbdFrame frame;
  frame.stamp = t;
  frame.intrinsics = k;
  const auto pixels = static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height);
  frame.rgb.assign(3 * pixels, 0);
  frame.depth.assign(pixels, 0);
  const Eigen::Isometry3d T_world_camera = ctx.trajectory->T_world_robot(t) * ctx.T_robot_camera;
  const Eigen::Vector3d origin = T_world_camera.translation();
  Rng rng = Rng::keyed(ctx.config->seed, kKeyCamera, frame_index);
  const double ray_range = cc.max_depth_m * 2.0;
  const double pixel_sigma = cc.pixel_noise / std::sqrt(2.0 / 3.0);  // the sum of 2 uniforms has sigma sqrt(2/3)
  int hint = -1;
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const std::size_t i =
          static_cast<std::size_t>(v) * static_cast<std::size_t>(k.width) + static_cast<std::size_t>(u);
      const Eigen::Vector3d ray_camera((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const double norm = ray_camera.norm();
      const Eigen::Vector3d dir = T_world_camera.linear() * (ray_camera / norm);
      const double noise = rng.normal(), pixel_noise = rng.uniform(-1.0, 1.0) + rng.uniform(-1.0, 1.0);
      const std::optional<RayHit> hit = ctx.world->cast(origin, dir, ray_range, hint);
      if (!hit) continue;
      const double z = hit->range_m / norm;  // depth along the optical axis
      const double shade = 0.35 + 0.65 * std::abs(hit->normal_world.dot(dir));
      const Eigen::Vector3d colour = surfaceColour(*hit, ctx.config->seed) * shade * 255.0;
      for (int ch = 0; ch < 3; ++ch)
        frame.rgb[3 * i + static_cast<std::size_t>(ch)] =
            static_cast<std::uint8_t>(std::clamp(colour[ch] + pixel_sigma * pixel_noise, 0.0, 255.0));
      const double z_measured = z + cc.depth_noise_coeff * z * z * noise;
      if (z >= cc.min_depth_m && z <= cc.max_depth_m && z_measured > 0)
        frame.depth[i] = static_cast<std::uint16_t>(std::clamp(std::round(z_measured / k.depth_scale_m), 1.0, 65535.0));
    }
  return frame;
}

}  // namespace tslam::hal::sim
