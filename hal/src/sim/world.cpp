#include "tslam/hal/sim/world.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "random.hpp"
#include "world_impl.hpp"

namespace tslam::hal::sim {

void buildWorld(const SimConfig& config, World::Impl& w);

namespace {

double degToRad(double deg) { return deg * std::numbers::pi / 180.0; }

// Readings of the fixed monitors: the field with a few % calibration
// scatter, except for the faulty ones.
void assignMonitorReadings(const SimConfig& config, World& world, std::vector<Monitor>& monitors) {
  Rng rng(hashKey(config.seed, 0x3017));
  for (Monitor& m : monitors) {
    m.true_dose_uSv_h = world.doseRate_uSv_h(m.position_world);
    m.reading_uSv_h = m.true_dose_uSv_h * (1.0 + rng.normal(0.03));
  }
  const int faulty = std::min<int>(config.ring.faulty_monitors, static_cast<int>(monitors.size()));
  for (int chosen = 0; chosen < faulty;) {
    Monitor& m = monitors[static_cast<std::size_t>(rng.uniform() * static_cast<double>(monitors.size()))];
    if (m.faulty()) continue;
    ++chosen;
    m.fault = static_cast<MonitorFault>(1 + static_cast<int>(rng.uniform() * 3));
    switch (m.fault) {
      case MonitorFault::stuck:  // frozen at a value unrelated to the field here
        m.reading_uSv_h = m.true_dose_uSv_h * (rng.uniform() < 0.5 ? rng.uniform(0.1, 0.4) : rng.uniform(3.0, 8.0));
        break;
      case MonitorFault::offset: m.reading_uSv_h = m.true_dose_uSv_h * config.radiation.monitor_offset_factor; break;
      default: m.reading_uSv_h = 0.0; break;
    }
  }
}

}  // namespace

Eigen::Isometry3d toIsometry(const MountConfig& mount) {
  if (mount.xyz_m.size() != 3) throw std::invalid_argument("mount xyz_m needs 3 values");
  if (mount.rpy_deg.size() != 3) throw std::invalid_argument("mount rpy_deg needs 3 values");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(mount.xyz_m[0], mount.xyz_m[1], mount.xyz_m[2]);
  T.linear() = (Eigen::AngleAxisd(degToRad(mount.rpy_deg[2]), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(degToRad(mount.rpy_deg[1]), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(degToRad(mount.rpy_deg[0]), Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return T;
}

void validate(const SimConfig& c) {
  auto fail = [](const std::string& what) { throw std::invalid_argument("sim." + what); };
  if (c.world != "ring" && c.world != "room" && c.world != "city")
    fail("world: '" + c.world + "' is not ring, room or city");
  if (!(c.duration_s > 0)) fail("duration_s: must be > 0");
  const RingConfig& r = c.ring;
  if (r.crown_height_m <= r.wall_height_m) fail("ring.crown_height_m: must be above wall_height_m");
  if (r.crown_height_m - r.wall_height_m > 0.5 * r.width_m) fail("ring.crown_height_m: arch rise above half the width");
  if (std::abs(r.path_lateral_offset_m) + 0.5 * r.door_opening_width_m > 0.5 * r.width_m)
    fail("ring.door_opening_width_m: the opening does not fit in the tunnel around the robot's lane");
  if (c.platform.kind != "mecanum" && c.platform.kind != "differential")
    fail("platform.kind: '" + c.platform.kind + "' is not mecanum or differential");
  if (c.lidar.output != "scans" && c.lidar.output != "packets" && c.lidar.output != "both")
    fail("lidar.output: '" + c.lidar.output + "' is not scans, packets or both");
  for (const auto* rate : {&c.lidar.rotation_hz, &c.camera.rate_hz, &c.encoders.rate_hz, &c.imu.rate_hz,
                           &c.radiation.probe_rate_hz, &c.trajectory.speed_m_s})
    if (!(*rate > 0)) fail("a rate or speed is not positive");
  if (c.camera.width < 2 || c.camera.height < 2) fail("camera.width/height: too small");
  if (c.lidar.grazing_cos_start < c.lidar.grazing_cos_full_dropout)
    fail("lidar.grazing_cos_start: must be >= grazing_cos_full_dropout");
  toIsometry(c.lidar_mount);
  toIsometry(c.camera_mount);
  toIsometry(c.imu_mount);
}

const char* toString(MonitorFault fault) noexcept {
  switch (fault) {
    case MonitorFault::none: return "none";
    case MonitorFault::stuck: return "stuck";
    case MonitorFault::offset: return "offset";
    case MonitorFault::dead: return "dead";
  }
  return "?";
}

World::World(const SimConfig& config) : impl_(std::make_unique<Impl>()) {
  validate(config);
  buildWorld(config, *impl_);
  assignMonitorReadings(config, *this, impl_->monitors);
}
World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

WorldKind World::kind() const noexcept { return impl_->kind; }

std::optional<RayHit> World::castRay(const Eigen::Vector3d& origin_world, const Eigen::Vector3d& direction_world,
                                     double max_range_m) const {
  int hint = -1;
  return impl_->cast(origin_world, direction_world, max_range_m, hint);
}

double World::referenceLength() const noexcept { return impl_->line.length(); }
bool World::referenceClosed() const noexcept { return impl_->line.closed(); }
Eigen::Isometry3d World::T_world_reference(double chainage_m) const { return impl_->line.frame(chainage_m); }
double World::chainage(const Eigen::Vector3d& p_world) const { return impl_->line.project(p_world); }
const std::vector<Door>& World::doors() const noexcept { return impl_->doors; }
const std::vector<Monitor>& World::monitors() const noexcept { return impl_->monitors; }
const std::vector<RadiationSource>& World::radiationSources() const noexcept { return impl_->sources; }
const std::vector<Stretch>& World::stretches() const noexcept { return impl_->stretches; }
const World::Impl& World::impl() const noexcept { return *impl_; }

double World::doseRate_uSv_h(const Eigen::Vector3d& p_world) const {
  double dose = impl_->background_uSv_h;
  for (const RadiationSource& s : impl_->sources)
    dose += s.dose_uSv_h_at_1m / std::max((s.position_world - p_world).squaredNorm(), 0.25);
  return dose;
}

std::size_t World::primitiveCount() const noexcept {
  const Impl& w = *impl_;
  return w.segments.size() + w.segment_boxes.size() + w.segment_pipes.size() + w.door_slabs.size() +
         w.galleries.size() + w.world_boxes.size() + (w.enclosure ? 1 : 0) + (w.ground_plane ? 1 : 0);
}

}  // namespace tslam::hal::sim
