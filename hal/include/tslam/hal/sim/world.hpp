#pragma once
// The simulated world: analytic geometry (planes, boxes, cylinders, arch
// sections) with a spatial index along the route, the route's reference line
// (chainage), the known landmarks (section doors), the fixed radiation
// monitors and the dose-rate field. Built once from a SimConfig; immutable.
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tslam/hal/sim/sim_config.hpp"

namespace tslam::hal::sim {

enum class WorldKind : std::uint8_t { ring, room, city };

// What a ray hit (drives LIDAR intensity and camera colour).
enum class Material : std::uint8_t {
  concrete_wall,
  floor,
  painted_wall,  // texture-poor
  magnet,
  support,
  tray,
  pipe,
  sign,  // retro-reflective position sign
  monitor,
  door_wall,
  door_frame,
  furniture,
  building,
  ground
};

struct RayHit {
  double range_m = 0.0;                                    // along the (unit) ray direction
  Eigen::Vector3d normal_world = Eigen::Vector3d::Zero();  // facing the ray origin
  Material material = Material::concrete_wall;
  Eigen::Vector2d surface_uv = Eigen::Vector2d::Zero();  // metres on the surface (texture coordinates)
  std::uint32_t surface_id = 0;                          // distinguishes surfaces for texturing
};

// A section door: a wall across the tunnel with a framed opening. Its frame:
// origin on the floor at the centre of the opening, in the wall's mid-plane;
// x along the tunnel towards increasing chainage, z up.
struct Door {
  std::string id;  // "door-01", ...
  double chainage_m = 0.0;
  Eigen::Isometry3d T_world_door = Eigen::Isometry3d::Identity();
  double opening_width_m = 0.0;
  double opening_height_m = 0.0;
  double wall_thickness_m = 0.0;
};

// How a fixed monitor can be wrong (docs/simulator.md, "fixed monitors"):
// stuck at a value unrelated to the field, mis-calibrated by a factor, dead
// (reads 0), drifting (its sensitivity wandered since calibration), or
// misplaced (the site's table puts it at the wrong chainage).
enum class MonitorFault : std::uint8_t { none, stuck, miscalibrated, dead, drifting, misplaced };
const char* toString(MonitorFault fault) noexcept;
// The kind named `name`; nullopt if it is none of the above.
std::optional<MonitorFault> monitorFaultFromString(const std::string& name) noexcept;
// "stuck,dead" -> the kinds; throws std::invalid_argument naming an unknown one.
std::vector<MonitorFault> parseMonitorFaultKinds(const std::string& comma_separated);

// A fixed radiation monitor on the tunnel wall.
struct Monitor {
  std::string id;  // "mon-001", ...
  Eigen::Vector3d position_world = Eigen::Vector3d::Zero();
  double chainage_m = 0.0;
  double reading_uSv_h = 0.0;    // what it reports
  double true_dose_uSv_h = 0.0;  // the field at its position
  // Where the site's table says it is: its true place, except when misplaced.
  Eigen::Vector3d listed_position_world = Eigen::Vector3d::Zero();
  double listed_chainage_m = 0.0;
  MonitorFault fault = MonitorFault::none;
  bool faulty() const noexcept { return fault != MonitorFault::none; }
};

struct RadiationSource {
  Eigen::Vector3d position_world = Eigen::Vector3d::Zero();
  double chainage_m = 0.0;
  double dose_uSv_h_at_1m = 0.0;
};

// An activated stretch of the tunnel (a magnet, a collimator): its dose rate
// is uniform across the section and falls off along the tunnel as a Gaussian
// of the chainage, peak_uSv_h * exp(-ds^2 / (2 sigma^2)).
struct HotSpot {
  double chainage_m = 0.0;
  double peak_uSv_h = 0.0;
  double sigma_m = 0.0;
};

// A stretch of the route with a special character.
struct Stretch {
  std::string kind;  // "gallery", "wide_area", "featureless", "texture_poor"
  double begin_m = 0.0;
  double end_m = 0.0;
};

class World {
 public:
  // Generates the world of config.world from the config and its seed.
  explicit World(const SimConfig& config);
  ~World();
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;

  WorldKind kind() const noexcept;

  // First surface along origin + t * direction (direction: unit vector,
  // world frame) with t in (0, max_range_m]; nullopt if none.
  std::optional<RayHit> castRay(const Eigen::Vector3d& origin_world, const Eigen::Vector3d& direction_world,
                                double max_range_m) const;

  // The route's reference line: the tunnel axis on the floor (ring), the
  // robot's nominal route (room, city). Chainage is arc length along it.
  double referenceLength() const noexcept;
  bool referenceClosed() const noexcept;
  // Frame on the reference line at a chainage (wrapped on a closed line):
  // origin on the floor, x along the line, y to the left (horizontal), z up.
  Eigen::Isometry3d T_world_reference(double chainage_m) const;
  // Chainage of the point of the reference line closest to p_world (on a
  // closed line in [0, length)).
  double chainage(const Eigen::Vector3d& p_world) const;

  const std::vector<Door>& doors() const noexcept;
  const std::vector<Monitor>& monitors() const noexcept;
  const std::vector<RadiationSource>& radiationSources() const noexcept;
  const std::vector<HotSpot>& hotSpots() const noexcept;
  const std::vector<Stretch>& stretches() const noexcept;
  // Dose rate at a point: background + inverse-square point sources + hot spots.
  double doseRate_uSv_h(const Eigen::Vector3d& p_world) const;
  // Number of primitives (for reports and the spatial-index test).
  std::size_t primitiveCount() const noexcept;

  struct Impl;
  const Impl& impl() const noexcept;  // for the simulator's sensor models (hal/src/sim)

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace tslam::hal::sim
