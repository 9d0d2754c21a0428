#include "tslam/hal/sim/world.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "tslam/geometry/rotation.hpp"
#include "random.hpp"
#include "world_impl.hpp"

namespace tslam::hal::sim {

void buildWorld(const SimConfig& config, World::Impl& w);

namespace {

using geometry::degToRad;

// Where a misplaced monitor is listed: the same lateral place and height in
// the reference frame, at a chainage shifted by +-[min, max] metres.
void misplace(const RadiationSimConfig& r, const World::Impl& w, Rng& rng, Monitor& m) {
  const double shift_m =
      (rng.uniform() < 0.5 ? -1.0 : 1.0) * rng.uniform(r.monitor_misplacement_min_m, r.monitor_misplacement_max_m);
  const Eigen::Vector3d p_reference = w.line.frame(m.chainage_m).inverse() * m.position_world;
  double listed_m = m.chainage_m + shift_m;
  if (w.line.closed()) listed_m = std::fmod(std::fmod(listed_m, w.line.length()) + w.line.length(), w.line.length());
  m.listed_chainage_m = listed_m;
  m.listed_position_world = w.line.frame(listed_m) * p_reference;
}

// A faulty monitor's reading (or its listed place) by kind.
void applyFault(const RadiationSimConfig& r, const World::Impl& w, Rng& rng, Monitor& m) {
  const double either_way = rng.uniform() < 0.5 ? -1.0 : 1.0;
  switch (m.fault) {
    case MonitorFault::stuck:  // frozen at a value unrelated to the field here
      m.reading_uSv_h = m.true_dose_uSv_h * (rng.uniform() < 0.5 ? rng.uniform(0.1, 0.4) : rng.uniform(3.0, 8.0));
      break;
    case MonitorFault::miscalibrated:
      m.reading_uSv_h = m.true_dose_uSv_h *
                        (either_way > 0 ? r.monitor_miscalibration_factor : 1.0 / r.monitor_miscalibration_factor);
      break;
    case MonitorFault::drifting:
      m.reading_uSv_h =
          m.true_dose_uSv_h * std::max(0.0, 1.0 + either_way * rng.uniform(r.monitor_drift_min, r.monitor_drift_max));
      break;
    case MonitorFault::misplaced: misplace(r, w, rng, m); break;
    case MonitorFault::dead: m.reading_uSv_h = 0.0; break;
    case MonitorFault::none: break;
  }
}

// Monitors stand where the losses are: one activated stretch near each.
void addHotSpots(const SimConfig& config, World::Impl& w) {
  const RadiationSimConfig& r = config.radiation;
  if (!r.monitor_hot_spots) return;
  Rng rng(hashKey(config.seed, 0x4075));
  for (const Monitor& m : w.monitors) {
    HotSpot h;
    h.chainage_m = m.chainage_m + rng.uniform(-r.hot_spot_offset_m, r.hot_spot_offset_m);
    h.peak_uSv_h = r.hot_spot_min_uSv_h * std::pow(r.hot_spot_max_uSv_h / r.hot_spot_min_uSv_h, rng.uniform());
    h.sigma_m = r.hot_spot_sigma_m;
    w.hot_spots.push_back(h);
  }
}

// Readings of the fixed monitors: the field with a few % calibration
// scatter, except for the faulty ones, whose kinds come in turn.
void assignMonitorReadings(const SimConfig& config, World& world, World::Impl& w) {
  std::vector<Monitor>& monitors = w.monitors;
  Rng rng(hashKey(config.seed, 0x3017));
  for (Monitor& m : monitors) {
    m.true_dose_uSv_h = world.doseRate_uSv_h(m.position_world);
    m.reading_uSv_h = m.true_dose_uSv_h * (1.0 + rng.normal(0.03));
    m.listed_position_world = m.position_world;
    m.listed_chainage_m = m.chainage_m;
  }
  const std::vector<MonitorFault> kinds = parseMonitorFaultKinds(config.ring.monitor_fault_kinds);
  const int faulty = kinds.empty() ? 0 : std::min<int>(config.ring.faulty_monitors, static_cast<int>(monitors.size()));
  for (int chosen = 0; chosen < faulty;) {
    Monitor& m = monitors[static_cast<std::size_t>(rng.uniform() * static_cast<double>(monitors.size()))];
    if (m.faulty()) continue;
    m.fault = kinds[static_cast<std::size_t>(chosen) % kinds.size()];
    ++chosen;
    applyFault(config.radiation, w, rng, m);
  }
}

}  // namespace

Eigen::Isometry3d toIsometry(const MountConfig& mount) {
  if (mount.xyz_m.size() != 3) throw std::invalid_argument("mount xyz_m needs 3 values");
  if (mount.rpy_deg.size() != 3) throw std::invalid_argument("mount rpy_deg needs 3 values");
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(mount.xyz_m[0], mount.xyz_m[1], mount.xyz_m[2]);
  T.linear() =
      geometry::rotationFromRpy(degToRad(mount.rpy_deg[0]), degToRad(mount.rpy_deg[1]), degToRad(mount.rpy_deg[2]));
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
  parseMonitorFaultKinds(r.monitor_fault_kinds);
  const RadiationSimConfig& rad = c.radiation;
  if (rad.monitor_drift_min > rad.monitor_drift_max) fail("radiation.monitor_drift_min: above monitor_drift_max");
  if (rad.monitor_misplacement_min_m > rad.monitor_misplacement_max_m)
    fail("radiation.monitor_misplacement_min_m: above monitor_misplacement_max_m");
  if (!(rad.hot_spot_min_uSv_h > 0) || rad.hot_spot_min_uSv_h > rad.hot_spot_max_uSv_h)
    fail("radiation.hot_spot_min_uSv_h: must be > 0 and <= hot_spot_max_uSv_h");
  if (!(rad.hot_spot_sigma_m > 0)) fail("radiation.hot_spot_sigma_m: must be > 0");
  toIsometry(c.lidar_mount);
  toIsometry(c.camera_mount);
  toIsometry(c.imu_mount);
}

const char* toString(MonitorFault fault) noexcept {
  switch (fault) {
    case MonitorFault::none: return "none";
    case MonitorFault::stuck: return "stuck";
    case MonitorFault::miscalibrated: return "miscalibrated";
    case MonitorFault::dead: return "dead";
    case MonitorFault::drifting: return "drifting";
    case MonitorFault::misplaced: return "misplaced";
  }
  return "?";
}

std::optional<MonitorFault> monitorFaultFromString(const std::string& name) noexcept {
  for (MonitorFault f : {MonitorFault::none, MonitorFault::stuck, MonitorFault::miscalibrated, MonitorFault::dead,
                         MonitorFault::drifting, MonitorFault::misplaced})
    if (name == toString(f)) return f;
  return std::nullopt;
}

std::vector<MonitorFault> parseMonitorFaultKinds(const std::string& comma_separated) {
  std::vector<MonitorFault> kinds;
  std::size_t begin = 0;
  while (begin <= comma_separated.size()) {
    const std::size_t end = std::min(comma_separated.find(',', begin), comma_separated.size());
    std::string name = comma_separated.substr(begin, end - begin);
    name.erase(0, name.find_first_not_of(' '));
    name.erase(name.find_last_not_of(' ') + 1);
    if (!name.empty()) {
      const auto kind = monitorFaultFromString(name);
      if (!kind || *kind == MonitorFault::none)
        throw std::invalid_argument("ring.monitor_fault_kinds: '" + name +
                                    "' is not stuck, miscalibrated, dead, drifting or misplaced");
      kinds.push_back(*kind);
    }
    begin = end + 1;
  }
  return kinds;
}

World::World(const SimConfig& config) : impl_(std::make_unique<Impl>()) {
  validate(config);
  buildWorld(config, *impl_);
  addHotSpots(config, *impl_);
  assignMonitorReadings(config, *this, *impl_);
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
const std::vector<HotSpot>& World::hotSpots() const noexcept { return impl_->hot_spots; }
const std::vector<Stretch>& World::stretches() const noexcept { return impl_->stretches; }
const World::Impl& World::impl() const noexcept { return *impl_; }

double World::doseRate_uSv_h(const Eigen::Vector3d& p_world) const {
  double dose = impl_->background_uSv_h;
  for (const RadiationSource& s : impl_->sources)
    dose += s.dose_uSv_h_at_1m / std::max((s.position_world - p_world).squaredNorm(), 0.25);
  if (impl_->hot_spots.empty()) return dose;
  const double s_m = impl_->line.project(p_world), length_m = impl_->line.length();
  for (const HotSpot& h : impl_->hot_spots) {
    double ds = std::abs(s_m - h.chainage_m);
    if (impl_->line.closed()) ds = std::min(ds, length_m - ds);
    if (ds < 6 * h.sigma_m) dose += h.peak_uSv_h * std::exp(-ds * ds / (2 * h.sigma_m * h.sigma_m));
  }
  return dose;
}

std::size_t World::primitiveCount() const noexcept {
  const Impl& w = *impl_;
  return w.segments.size() + w.segment_boxes.size() + w.segment_pipes.size() + w.door_slabs.size() +
         w.galleries.size() + w.world_boxes.size() + (w.enclosure ? 1 : 0) + (w.ground_plane ? 1 : 0);
}

}  // namespace tslam::hal::sim
