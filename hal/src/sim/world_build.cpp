// Generation of the worlds (ring tunnel, room, city) from the config.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "random.hpp"
#include "world_impl.hpp"

namespace tslam::hal::sim {

namespace {

constexpr double kSegmentLength = 2.0;  // tunnel chord length: sagitta < 1 mm on a 1 km radius
constexpr double kOpen = 1e3;
constexpr double kSeamMargin = 40.0;  // nothing special placed near chainage 0 of the ring

std::string numbered(const char* prefix, std::size_t i, int width) {
  std::string n = std::to_string(i);
  while (static_cast<int>(n.size()) < width) n.insert(n.begin(), '0');
  return std::string(prefix) + n;
}

struct Interval {
  double begin, end;
  bool overlaps(double b, double e, double margin) const { return b < end + margin && e > begin - margin; }
};

class RingBuilder {
 public:
  RingBuilder(const SimConfig& config, World::Impl& world)
      : c_(config.ring), cfg_(config), w_(world), rng_(hashKey(config.seed, 0x301D)) {}

  void build() {
    buildLine();
    buildSegments();
    placeDoors();
    placeStretches();
    applyProfiles();
    addExtrudedFeatures();
    addMagnetsAndSigns();
    addDoors();
    addMonitorsAndSources();
    flatten();
  }

 private:
  double C() const { return w_.line.length(); }

  void buildLine() {
    const int n = c_.straight_sections;
    const double arc = (c_.circumference_m - n * c_.straight_length_m) / n;
    if (arc <= 0) throw std::invalid_argument("sim.ring: straight sections longer than the circumference");
    ReferenceLine line(Eigen::Vector2d::Zero(), 0.0);
    for (int i = 0; i < n; ++i) {
      if (c_.straight_length_m > 0) line.addStraight(c_.straight_length_m);
      line.addArc(arc, 2 * std::numbers::pi / (n * arc));
    }
    line.setClosed(true);
    line.setHeightSine(c_.floor_height_amplitude_m, c_.floor_height_periods);
    w_.line = line;
  }

  void buildSegments() {
    const auto n = static_cast<std::size_t>(std::max(8.0, std::round(C() / kSegmentLength)));
    const double L = C() / static_cast<double>(n);
    std::vector<Eigen::Vector3d> knots(n), axis(n);
    for (std::size_t k = 0; k < n; ++k) knots[k] = w_.line.position(static_cast<double>(k) * L);
    w_.segments.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d chord = knots[(k + 1) % n] - knots[k];
      axis[k] = chord.normalized();
      Segment& s = w_.segments[k];
      s.origin_world = knots[k];
      s.s0 = static_cast<double>(k) * L;
      s.chord = chord.norm();
      s.arc_per_chord = L / s.chord;
      const Eigen::Vector3d z =
          (Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ().dot(axis[k]) * axis[k]).normalized();
      s.R_local_world.row(0) = axis[k].transpose();
      s.R_local_world.row(1) = z.cross(axis[k]).transpose();
      s.R_local_world.row(2) = z.transpose();
    }
    for (std::size_t k = 0; k < n; ++k)
      w_.segments[k].mitre_normal_world = (axis[(k + n - 1) % n] + axis[k]).normalized();
    seg_boxes_.resize(n);
    seg_pipes_.resize(n);
  }

  double segmentLength() const { return C() / static_cast<double>(w_.segments.size()); }

  // A free spot of `length` for a stretch, away from doors and other stretches.
  std::optional<double> freeSpot(double length, double margin) {
    for (int attempt = 0; attempt < 200; ++attempt) {
      const double b = rng_.uniform(kSeamMargin, C() - kSeamMargin - length);
      const bool clear = std::none_of(taken_.begin(), taken_.end(),
                                      [&](const Interval& i) { return i.overlaps(b, b + length, margin); });
      if (clear) return b;
    }
    return std::nullopt;
  }

  void placeDoors() {
    if (c_.door_spacing_m <= 0) return;
    const double L = segmentLength();
    for (double s = 0.5 * c_.door_spacing_m; s < C() - kSeamMargin;
         s += c_.door_spacing_m + rng_.uniform(-c_.door_spacing_jitter_m, c_.door_spacing_jitter_m)) {
      const int k = w_.segmentAtChainage(s);
      door_chainages_.push_back((k + 0.5) * L);
      taken_.push_back({door_chainages_.back() - 6, door_chainages_.back() + 6});
    }
  }

  void placeStretches() {
    for (int i = 0; i < c_.gallery_count; ++i)
      if (auto b = freeSpot(c_.gallery_width_m, 20)) {
        w_.stretches.push_back({"gallery", *b, *b + c_.gallery_width_m});
        taken_.push_back({*b, *b + c_.gallery_width_m});
      }
    for (int i = 0; i < c_.wide_area_count; ++i)
      if (auto b = freeSpot(c_.wide_area_length_m, 20)) {
        w_.stretches.push_back({"wide_area", *b, *b + c_.wide_area_length_m});
        taken_.push_back({*b, *b + c_.wide_area_length_m});
      }
    auto anywhere = [&](const char* kind, int count, double length) {
      for (int i = 0; i < count; ++i) {
        const double b = rng_.uniform(kSeamMargin, std::max(kSeamMargin, C() - kSeamMargin - length));
        w_.stretches.push_back({kind, b, std::min(b + length, C() - kSeamMargin)});
      }
    };
    anywhere("featureless", c_.featureless_stretch_count, c_.featureless_stretch_length_m);
    anywhere("texture_poor", c_.texture_poor_stretch_count, c_.texture_poor_stretch_length_m);
  }

  bool inStretch(const char* kind, double b, double e) const {
    return std::any_of(w_.stretches.begin(), w_.stretches.end(),
                       [&](const Stretch& s) { return s.kind == kind && b < s.end_m && e > s.begin_m; });
  }
  bool nearDoor(double b, double e, double margin) const {
    return std::any_of(door_chainages_.begin(), door_chainages_.end(),
                       [&](double d) { return b < d + margin && e > d - margin; });
  }

  void applyProfiles() {
    const double L = segmentLength();
    for (Segment& s : w_.segments) {
      s.profile.yl = 0.5 * c_.width_m;
      s.profile.yr = -0.5 * c_.width_m;
      if (inStretch("wide_area", s.s0, s.s0 + L)) s.profile.yr -= c_.wide_area_extra_width_m;
      s.profile.wall_h = c_.wall_height_m;
      s.profile.crown = c_.crown_height_m;
      s.profile.updateArch();
      s.texture_poor = inStretch("texture_poor", s.s0, s.s0 + L);
    }
    for (const Stretch& g : w_.stretches)
      if (g.kind == "gallery") addGallery(g);
  }

  void addGallery(const Stretch& g) {
    const double centre = 0.5 * (g.begin_m + g.end_m);
    const int k = w_.segmentAtChainage(centre);
    const Segment& seg = w_.segments[static_cast<std::size_t>(k)];
    Gallery gal;
    gal.R_local_world = seg.R_local_world;
    gal.origin_world = seg.origin_world;
    const double xc = (centre - seg.s0) / seg.arc_per_chord;
    gal.lo = {xc - 0.5 * c_.gallery_width_m, seg.profile.yr - c_.gallery_depth_m, 0.0};
    gal.hi = {xc + 0.5 * c_.gallery_width_m, seg.profile.yr + 0.05, std::min(c_.wall_height_m, 2.6)};
    gal.id = static_cast<std::uint32_t>(w_.galleries.size());
    const int index = static_cast<int>(w_.galleries.size());
    w_.galleries.push_back(gal);
    for (int j = w_.segmentAtChainage(g.begin_m - 0.5); j <= w_.segmentAtChainage(g.end_m + 0.5); ++j)
      w_.segments[static_cast<std::size_t>(j)].gallery = index;
  }

  // A box spanning chainage [sa, sb] with its cross-section in each segment's frame.
  void addBoxAlong(double sa, double sb, double y0, double y1, double z0, double z1, Material m) {
    const std::uint32_t id = next_id_++;
    for (int k = w_.segmentAtChainage(sa); k <= w_.segmentAtChainage(sb); ++k) {
      const Segment& s = w_.segments[static_cast<std::size_t>(k)];
      const double x0 = sa < s.s0 ? -kOpen : (sa - s.s0) / s.arc_per_chord;
      const double x1 = sb > s.s0 + segmentLength() ? kOpen : (sb - s.s0) / s.arc_per_chord;
      seg_boxes_[static_cast<std::size_t>(k)].push_back({{x0, y0, z0}, {x1, y1, z1}, m, id});
    }
  }

  void addExtrudedFeatures() {
    const double L = segmentLength();
    for (std::size_t k = 0; k < w_.segments.size(); ++k) {
      const Segment& s = w_.segments[k];
      const double yr = s.profile.yr;
      for (double z : {1.0, 1.35, 1.7})  // cable trays on the outer wall
        seg_boxes_[k].push_back({{-kOpen, yr, z}, {kOpen, yr + 0.45, z + 0.06}, Material::tray, 10});
      seg_pipes_[k].push_back({yr + 0.2, 1.95, 0.08, Material::pipe, 11});
      if (!inStretch("featureless", s.s0, s.s0 + L) && !nearDoor(s.s0, s.s0 + L, 5))  // beam pipe between magnets
        seg_pipes_[k].push_back({s.profile.yl - 0.55, 0.7, 0.04, Material::magnet, 12});
    }
  }

  void addMagnetsAndSigns() {
    const double yl = 0.5 * c_.width_m;
    const double gap = (c_.half_cell_m - 4 * c_.dipole_length_m - c_.quadrupole_length_m) / 5;
    if (gap < 0.1) throw std::invalid_argument("sim.ring: 4 dipoles and a quadrupole do not fit in a half-cell");
    for (double cell = 0; cell + c_.half_cell_m <= C() - 1; cell += c_.half_cell_m) {
      const double sign_s = cell + 0.5 * gap;
      addBoxAlong(sign_s - 0.15, sign_s + 0.15, yl - 0.03, yl, 1.45, 1.65, Material::sign);
      double s = cell + gap;
      for (int m = 0; m < 5; ++m) {
        const double len = m < 4 ? c_.dipole_length_m : c_.quadrupole_length_m;
        if (!inStretch("featureless", s, s + len) && !nearDoor(s, s + len, 5)) addMagnet(s, len, m == 4, yl);
        s += len + gap;
      }
    }
  }

  void addMagnet(double s, double len, bool quadrupole, double yl) {
    if (quadrupole) {
      addBoxAlong(s, s + len, yl - 0.9, yl - 0.2, 0.3, 1.1, Material::magnet);
      addBoxAlong(s + 0.5 * len - 0.2, s + 0.5 * len + 0.2, yl - 0.7, yl - 0.4, 0.0, 0.3, Material::support);
      return;
    }
    addBoxAlong(s, s + len, yl - 0.85, yl - 0.15, 0.35, 1.0, Material::magnet);
    for (double f : {0.25, 0.75})
      addBoxAlong(s + f * len - 0.15, s + f * len + 0.15, yl - 0.7, yl - 0.3, 0.0, 0.35, Material::support);
  }

  void addDoors() {
    const double half_w = 0.5 * c_.door_opening_width_m;
    const double yc = c_.path_lateral_offset_m;
    for (std::size_t i = 0; i < door_chainages_.size(); ++i) {
      const double s = door_chainages_[i];
      const int k = w_.segmentAtChainage(s);
      Segment& seg = w_.segments[static_cast<std::size_t>(k)];
      DoorSlab slab;
      slab.x = 0.5 * seg.chord;
      slab.y0 = yc - half_w;
      slab.y1 = yc + half_w;
      slab.z1 = c_.door_opening_height_m;
      slab.id = 200 + static_cast<std::uint32_t>(i);
      seg.door = static_cast<int>(w_.door_slabs.size());
      w_.door_slabs.push_back(slab);
      // The frame around the opening, proud of both faces.
      const double fx = slab.half_thickness + 0.05;
      auto frame = [&](double y0, double y1, double z0, double z1) {
        seg_boxes_[static_cast<std::size_t>(k)].push_back(
            {{slab.x - fx, y0, z0}, {slab.x + fx, y1, z1}, Material::door_frame, slab.id});
      };
      frame(slab.y0 - 0.1, slab.y0, 0, slab.z1 + 0.1);
      frame(slab.y1, slab.y1 + 0.1, 0, slab.z1 + 0.1);
      frame(slab.y0 - 0.1, slab.y1 + 0.1, slab.z1, slab.z1 + 0.1);
      Door door;
      door.id = numbered("door-", i + 1, 2);
      door.chainage_m = s;
      door.T_world_door.linear() = seg.R_local_world.transpose();
      door.T_world_door.translation() =
          seg.origin_world + seg.R_local_world.transpose() * Eigen::Vector3d(slab.x, yc, 0);
      door.opening_width_m = c_.door_opening_width_m;
      door.opening_height_m = c_.door_opening_height_m;
      door.wall_thickness_m = 2 * slab.half_thickness;
      w_.doors.push_back(door);
    }
  }

  void addMonitorsAndSources() {
    const RadiationSimConfig& r = cfg_.radiation;
    w_.background_uSv_h = r.background_uSv_h;
    for (int i = 0; i < r.source_count; ++i) {
      const double s = rng_.uniform(0, C());
      RadiationSource src;
      src.chainage_m = s;
      src.position_world = w_.line.frame(s) * Eigen::Vector3d(0, 0.5 * c_.width_m - 0.5, 0.7);
      src.dose_uSv_h_at_1m = r.max_source_uSv_h_at_1m * rng_.uniform(0.1, 1.0);
      w_.sources.push_back(src);
    }
    for (double s = rng_.uniform(0.2, 1.0) * c_.monitor_spacing_m; s < C() - 1;
         s += c_.monitor_spacing_m * rng_.uniform(0.4, 1.6)) {
      if (nearDoor(s, s, 1.0)) continue;
      const Segment& seg = w_.segments[static_cast<std::size_t>(w_.segmentAtChainage(s))];
      const double yr = seg.profile.yr;
      addBoxAlong(s - 0.12, s + 0.12, yr, yr + 0.15, 0.45, 0.8, Material::monitor);
      Monitor m;
      m.id = numbered("mon-", w_.monitors.size() + 1, 3);
      m.chainage_m = s;
      m.position_world = seg.origin_world + seg.R_local_world.transpose() *
                                                Eigen::Vector3d((s - seg.s0) / seg.arc_per_chord, yr + 0.15, 0.62);
      m.chainage_m = w_.line.project(m.position_world);
      w_.monitors.push_back(m);
    }
  }

  void flatten() {
    for (std::size_t k = 0; k < w_.segments.size(); ++k) {
      Segment& s = w_.segments[k];
      s.box_begin = static_cast<std::uint32_t>(w_.segment_boxes.size());
      w_.segment_boxes.insert(w_.segment_boxes.end(), seg_boxes_[k].begin(), seg_boxes_[k].end());
      s.box_end = static_cast<std::uint32_t>(w_.segment_boxes.size());
      s.pipe_begin = static_cast<std::uint32_t>(w_.segment_pipes.size());
      w_.segment_pipes.insert(w_.segment_pipes.end(), seg_pipes_[k].begin(), seg_pipes_[k].end());
      s.pipe_end = static_cast<std::uint32_t>(w_.segment_pipes.size());
    }
  }

  const RingConfig& c_;
  const SimConfig& cfg_;
  World::Impl& w_;
  Rng rng_;
  std::vector<std::vector<Box>> seg_boxes_;
  std::vector<std::vector<PipeX>> seg_pipes_;
  std::vector<double> door_chainages_;
  std::vector<Interval> taken_;
  std::uint32_t next_id_ = 1000;
};

// The room: 4 lanes of a zig-zag, U-turns at the ends, a return lane along
// one wall; boxes stand where the route does not go. Laid out for 5 m and scaled.
void buildRoom(const SimConfig& config, World::Impl& w) {
  const double k = config.room.size_m / 5.0;
  const double lane = 2.4 * k, u_turn = 0.45 * k, corner = 0.5 * k;
  ReferenceLine line(Eigen::Vector2d(1.3 * k, 1.0 * k), 0.0);
  for (int i = 0; i < 4; ++i) {
    line.addStraight(lane);
    if (i < 3) line.addArc(std::numbers::pi * u_turn, (i % 2 == 0 ? 1.0 : -1.0) / u_turn);
  }
  line.addArc(0.5 * std::numbers::pi * corner, 1.0 / corner);
  line.addStraight(1.7 * k);
  line.addArc(0.5 * std::numbers::pi * corner, 1.0 / corner);
  line.setClosed(true);
  w.line = line;
  const double S = config.room.size_m, H = config.room.height_m;
  w.enclosure = Box{{0, 0, 0}, {S, S, H}, Material::concrete_wall, 0};
  auto box = [&](double x0, double y0, double x1, double y1, double h) {
    w.world_boxes.push_back({{x0 * k, y0 * k, 0},
                             {x1 * k, y1 * k, h * k},
                             Material::furniture,
                             static_cast<std::uint32_t>(10 + w.world_boxes.size())});
  };
  box(0.0, 4.4, 0.6, 5.0, 0.8);   // low shelf in a corner
  box(4.5, 0.0, 5.0, 1.5, 1.0);   // cupboard
  box(2.0, 4.5, 3.0, 5.0, 0.75);  // table against the wall
  box(0.0, 0.0, 0.4, 0.6, 1.8);   // tall cabinet
  box(4.6, 3.0, 5.0, 3.6, 1.2);   // box on the right wall
}

// A square street grid; the route goes round the inner blocks.
void buildCity(const SimConfig& config, World::Impl& w) {
  const CityConfig& c = config.city;
  const double pitch = c.block_size_m + c.street_width_m;
  const double side = (c.blocks - 2) * pitch;
  const double r = std::min(c.corner_radius_m, 0.45 * c.street_width_m + 0.5 * side);
  ReferenceLine line(Eigen::Vector2d(pitch + r, pitch), 0.0);
  for (int i = 0; i < 4; ++i) {
    line.addStraight(side - 2 * r);
    line.addArc(0.5 * std::numbers::pi * r, 1.0 / r);
  }
  line.setClosed(true);
  w.line = line;
  w.ground_plane = true;
  Rng rng(hashKey(config.seed, 0xC17));
  for (int bx = 0; bx < c.blocks; ++bx)
    for (int by = 0; by < c.blocks; ++by) {
      const double x0 = bx * pitch + 0.5 * c.street_width_m, y0 = by * pitch + 0.5 * c.street_width_m;
      const double half = 0.5 * c.block_size_m;
      for (int lot = 0; lot < 4; ++lot) {  // four lots per block, each a building with a setback
        const double lx = x0 + (lot % 2) * half, ly = y0 + (lot / 2) * half;
        const double sx = rng.uniform(0.5, 3.0), sy = rng.uniform(0.5, 3.0);
        const double h =
            rng.uniform(c.min_building_height_m, std::max(c.min_building_height_m, c.max_building_height_m));
        w.world_boxes.push_back({{lx + sx, ly + sy, 0},
                                 {lx + half - sx, ly + half - sy, h},
                                 Material::building,
                                 static_cast<std::uint32_t>(10 + w.world_boxes.size())});
      }
    }
}

void addOpenSources(const SimConfig& config, World::Impl& w) {
  Rng rng(hashKey(config.seed, 0x5A5));
  w.background_uSv_h = config.radiation.background_uSv_h;
  for (int i = 0; i < config.radiation.source_count; ++i) {
    const double s = rng.uniform(0, w.line.length());
    RadiationSource src;
    src.chainage_m = s;
    src.position_world = w.line.frame(s) * Eigen::Vector3d(0, rng.uniform(-0.3, 0.3), 0.3);
    src.dose_uSv_h_at_1m = config.radiation.max_source_uSv_h_at_1m * rng.uniform(0.1, 1.0);
    w.sources.push_back(src);
  }
}

}  // namespace

void Profile::updateArch() {
  const double half = 0.5 * (yl - yr);
  yc = 0.5 * (yl + yr);
  zc = (crown * crown - wall_h * wall_h - half * half) / (2 * (crown - wall_h));
  radius = crown - zc;
}

void buildWorld(const SimConfig& config, World::Impl& w);
void buildWorld(const SimConfig& config, World::Impl& w) {
  w.seed = config.seed;
  if (config.world == "ring") {
    w.kind = WorldKind::ring;
    w.roughness_m = config.ring.wall_roughness_m;
    RingBuilder(config, w).build();
  } else if (config.world == "room") {
    w.kind = WorldKind::room;
    buildRoom(config, w);
    addOpenSources(config, w);
  } else if (config.world == "city") {
    w.kind = WorldKind::city;
    buildCity(config, w);
    addOpenSources(config, w);
  } else {
    throw std::invalid_argument("sim.world: unknown world '" + config.world + "' (ring, room or city)");
  }
}

}  // namespace tslam::hal::sim
