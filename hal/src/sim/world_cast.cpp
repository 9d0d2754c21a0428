// Ray casting through the World's primitives.
#include <algorithm>
#include <cmath>
#include <limits>

#include "random.hpp"
#include "world_impl.hpp"

namespace tslam::hal::sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = 1e-9;
constexpr double kOpen = 1e3;  // box extent "continues into the next segment"

struct LocalHit {
  double t = kInf;
  Eigen::Vector3d normal_local = Eigen::Vector3d::Zero();
  const Eigen::Matrix3d* R_local_world = nullptr;  // nullptr: normal already in world
  Material material = Material::concrete_wall;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  std::uint32_t id = 0;
};

Eigen::Vector3d safeInverse(const Eigen::Vector3d& d) {
  Eigen::Vector3d inv;
  for (int i = 0; i < 3; ++i) inv[i] = 1.0 / (std::abs(d[i]) > 1e-30 ? d[i] : 1e-30);
  return inv;
}

// Entry and exit of a box along o + t d; `axis` is the entry face's axis.
bool slab(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& o, const Eigen::Vector3d& inv,
          double& tn, double& tf, int& axis) {
  tn = -kInf;
  tf = kInf;
  axis = 0;
  for (int i = 0; i < 3; ++i) {
    double t1 = (lo[i] - o[i]) * inv[i], t2 = (hi[i] - o[i]) * inv[i];
    if (t1 > t2) std::swap(t1, t2);
    if (t1 > tn) {
      tn = t1;
      axis = i;
    }
    tf = std::min(tf, t2);
  }
  return tn <= tf;
}

// Exit of the interior of a box (o inside); the exit face's axis in `axis`.
double boxExit(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
               int& axis) {
  double t = kInf;
  axis = 2;
  for (int i = 0; i < 3; ++i) {
    double ti = kInf;
    if (d[i] > 0) ti = (hi[i] - o[i]) / d[i];
    if (d[i] < 0) ti = (lo[i] - o[i]) / d[i];
    if (ti < t) {
      t = ti;
      axis = i;
    }
  }
  return t;
}

Eigen::Vector2d faceUv(const Eigen::Vector3d& p, int axis) {
  if (axis == 0) return {p.y(), p.z()};
  if (axis == 1) return {p.x(), p.z()};
  return {p.x(), p.y()};
}

Eigen::Vector3d axisNormal(int axis, double direction_component) {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  n[axis] = direction_component > 0 ? -1.0 : 1.0;
  return n;
}

bool insideProfile(const Profile& p, const Eigen::Vector3d& q) {
  const double dy = q.y() - p.yc, dz = q.z() - p.zc;
  return q.z() >= -1e-6 && q.y() <= p.yl + 1e-6 && q.y() >= p.yr - 1e-6 &&
         dy * dy + dz * dz <= p.radius * p.radius + 1e-6;
}

enum class ProfileSurface { none, floor, left, right, arch };

// Where a ray from inside the (convex) profile leaves it.
double profileExit(const Profile& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d, ProfileSurface& surface) {
  double t = kInf;
  surface = ProfileSurface::none;
  if (d.z() < 0) {
    t = -o.z() / d.z();
    surface = ProfileSurface::floor;
  }
  if (d.y() > 0 && (p.yl - o.y()) / d.y() < t) {
    t = (p.yl - o.y()) / d.y();
    surface = ProfileSurface::left;
  }
  if (d.y() < 0 && (p.yr - o.y()) / d.y() < t) {
    t = (p.yr - o.y()) / d.y();
    surface = ProfileSurface::right;
  }
  const double a = d.y() * d.y() + d.z() * d.z();
  if (a > 1e-18) {
    const double oy = o.y() - p.yc, oz = o.z() - p.zc;
    const double b = 2 * (oy * d.y() + oz * d.z()), c = oy * oy + oz * oz - p.radius * p.radius;
    const double disc = b * b - 4 * a * c;
    if (disc >= 0) {
      const double ta = (-b + std::sqrt(disc)) / (2 * a);
      if (ta < t) {
        t = ta;
        surface = ProfileSurface::arch;
      }
    }
  }
  return t;
}

}  // namespace

double World::Impl::roughness(double u, double v) const {
  if (roughness_m <= 0) return 0.0;
  // Bilinear value noise on a 0.5 m lattice, in [-1, 1] x roughness.
  const double fu = u * 2.0, fv = v * 2.0;
  const double iu = std::floor(fu), iv = std::floor(fv);
  const double au = fu - iu, av = fv - iv;
  auto lattice = [&](double x, double y) {
    const auto key = hashKey(seed ^ 0x5EEDull, static_cast<std::uint64_t>(static_cast<std::int64_t>(x)),
                             static_cast<std::uint64_t>(static_cast<std::int64_t>(y)));
    return static_cast<double>(key >> 11) * 0x1.0p-53 * 2.0 - 1.0;
  };
  const double top = lattice(iu, iv) * (1 - au) + lattice(iu + 1, iv) * au;
  const double bottom = lattice(iu, iv + 1) * (1 - au) + lattice(iu + 1, iv + 1) * au;
  return roughness_m * (top * (1 - av) + bottom * av);
}

int World::Impl::segmentAtChainage(double s) const {
  const auto n = static_cast<int>(segments.size());
  const double L = line.length() / n;
  const int k = static_cast<int>(std::floor(line.wrap(s) / L));
  return std::clamp(k, 0, n - 1);
}

int World::Impl::locate(const Eigen::Vector3d& p, int hint) const {
  const auto n = static_cast<int>(segments.size());
  int k = hint >= 0 && hint < n ? hint : segmentAtChainage(line.project(p));
  for (int step = 0; step < n; ++step) {
    const Segment& s = segments[static_cast<std::size_t>(k)];
    const Segment& next = segments[static_cast<std::size_t>((k + 1) % n)];
    if (s.mitre_normal_world.dot(p - s.origin_world) < 0) {
      k = (k - 1 + n) % n;
    } else if (next.mitre_normal_world.dot(p - next.origin_world) > 0) {
      k = (k + 1) % n;
    } else {
      return k;
    }
  }
  return k;
}

std::optional<RayHit> World::Impl::cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_range,
                                        int& segment_hint) const {
  return kind == WorldKind::ring ? castTunnel(o, d, max_range, segment_hint) : castOpen(o, d, max_range);
}

namespace {

RayHit toWorldHit(const LocalHit& h, const Eigen::Vector3d& d) {
  RayHit out;
  out.range_m = h.t;
  out.normal_world = h.R_local_world ? Eigen::Vector3d(h.R_local_world->transpose() * h.normal_local) : h.normal_local;
  if (out.normal_world.dot(d) > 0) out.normal_world = -out.normal_world;
  out.material = h.material;
  out.surface_uv = h.uv;
  out.surface_id = h.id;
  return out;
}

void castBoxes(const Box* begin, const Box* end, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
               const Eigen::Vector3d& inv, double t_enter, double t_limit, LocalHit& best, double u0) {
  for (const Box* b = begin; b != end; ++b) {
    double tn, tf;
    int axis;
    if (!slab(b->lo, b->hi, o, inv, tn, tf, axis)) continue;
    if (tn < t_enter - kEps) {
      // Already inside where the ray entered this segment: only a box that
      // continues from the previous segment counts, hit at the mitre plane.
      if (t_enter <= 0 || tf < t_enter || (b->lo.x() > -kOpen + 1 && b->hi.x() < kOpen - 1)) continue;
      tn = t_enter;
    }
    if (tn >= t_limit || tn >= best.t || tn > tf) continue;
    const Eigen::Vector3d p = o + tn * d;
    best.t = tn;
    best.normal_local = axisNormal(axis, d[axis]);
    best.material = b->material;
    best.uv = faceUv(p, axis) + Eigen::Vector2d(axis == 0 ? 0.0 : u0, 0.0);
    best.id = b->id;
  }
}

void castPipes(const PipeX* begin, const PipeX* end, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_enter,
               double t_limit, LocalHit& best, double u0) {
  const double a = d.y() * d.y() + d.z() * d.z();
  if (a < 1e-18) return;
  for (const PipeX* c = begin; c != end; ++c) {
    const double oy = o.y() - c->y, oz = o.z() - c->z;
    const double b = 2 * (oy * d.y() + oz * d.z()), cc = oy * oy + oz * oz - c->radius * c->radius;
    const double disc = b * b - 4 * a * cc;
    if (disc < 0) continue;
    const double t = (-b - std::sqrt(disc)) / (2 * a);
    if (t < t_enter || t >= t_limit || t >= best.t) continue;
    const Eigen::Vector3d p = o + t * d;
    best.t = t;
    best.normal_local = Eigen::Vector3d(0, p.y() - c->y, p.z() - c->z) / c->radius;
    best.material = c->material;
    best.uv = {u0 + p.x(), std::atan2(p.z() - c->z, p.y() - c->y) * c->radius};
    best.id = c->id;
  }
}

void castDoor(const DoorSlab& door, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_enter, double t_limit,
              LocalHit& best) {
  if (std::abs(d.x()) < 1e-12) return;
  double tn = (door.x - door.half_thickness - o.x()) / d.x(), tf = (door.x + door.half_thickness - o.x()) / d.x();
  if (tn > tf) std::swap(tn, tf);
  const double t0 = std::max(tn, t_enter);
  if (t0 > tf || t0 >= std::min(t_limit, best.t)) return;
  const Eigen::Vector3d p = o + t0 * d;
  const bool in_opening = p.y() >= door.y0 && p.y() <= door.y1 && p.z() <= door.z1;
  if (!in_opening) {
    if (tn < t_enter) return;  // started inside the wall's plane outside the opening: not a ray from the tunnel
    best.t = t0;
    best.normal_local = {d.x() > 0 ? -1.0 : 1.0, 0, 0};
    best.material = Material::door_wall;
    best.uv = {p.y(), p.z()};
    best.id = door.id;
    return;
  }
  // Through the opening: the reveals (sides, lintel) may stop the ray inside the wall.
  int axis;
  const double t_reveal = boxExit({-kInf, door.y0, -kInf}, {kInf, door.y1, door.z1}, p, d, axis) + t0;
  if (t_reveal < tf && t_reveal < std::min(t_limit, best.t)) {
    best.t = t_reveal;
    best.normal_local = axisNormal(axis, d[axis]);
    best.material = Material::door_wall;
    best.uv = {o.x() + t_reveal * d.x(), axis == 1 ? p.z() : p.y()};
    best.id = door.id;
  }
}

// Where a ray leaves segment k through one of its mitre planes; k_next is
// the segment it enters there (-1: it never leaves).
double mitreExit(const std::vector<Segment>& segments, int k, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                 int& k_next) {
  const auto n = static_cast<int>(segments.size());
  const Segment& seg = segments[static_cast<std::size_t>(k)];
  const Segment& next = segments[static_cast<std::size_t>((k + 1) % n)];
  double t_exit = kInf;
  k_next = -1;
  if (const double de = next.mitre_normal_world.dot(d); de > 1e-12) {
    t_exit = next.mitre_normal_world.dot(next.origin_world - o) / de;
    k_next = (k + 1) % n;
  }
  if (const double ds = seg.mitre_normal_world.dot(d); ds < -1e-12) {
    const double t = seg.mitre_normal_world.dot(seg.origin_world - o) / ds;
    if (t < t_exit) {
      t_exit = t;
      k_next = (k - 1 + n) % n;
    }
  }
  return t_exit;
}

// The hit on a segment's own cross-section at p_local (segment frame), before wall roughness.
LocalHit profileHit(const Segment& seg, const Eigen::Vector3d& p_local, double t, ProfileSurface surface) {
  const Eigen::Vector3d& p = p_local;
  const double u0 = seg.s0;
  LocalHit hit;
  hit.t = t;
  hit.R_local_world = &seg.R_local_world;
  hit.material = surface == ProfileSurface::floor ? Material::floor
                 : seg.texture_poor               ? Material::painted_wall
                                                  : Material::concrete_wall;
  switch (surface) {
    case ProfileSurface::floor:
      hit.normal_local = Eigen::Vector3d::UnitZ();
      hit.uv = {u0 + p.x(), p.y()};
      hit.id = 1;
      break;
    case ProfileSurface::left:
    case ProfileSurface::right:
      hit.normal_local = Eigen::Vector3d(0, surface == ProfileSurface::left ? -1.0 : 1.0, 0);
      hit.uv = {u0 + p.x(), p.z() + (surface == ProfileSurface::left ? 0.0 : 10.0)};
      hit.id = surface == ProfileSurface::left ? 2 : 3;
      break;
    default: {
      const Eigen::Vector3d radial(0, p.y() - seg.profile.yc, p.z() - seg.profile.zc);
      hit.normal_local = -radial / seg.profile.radius;
      hit.uv = {u0 + p.x(), 20.0 + std::atan2(radial.y(), radial.z()) * seg.profile.radius};
      hit.id = 4;
      break;
    }
  }
  return hit;
}

// A ray that meets the right wall at a gallery's mouth goes on into the gallery.
void throughGalleryMouth(const Gallery& g, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_wall,
                         LocalHit& hit) {
  const Eigen::Vector3d og = g.R_local_world * (o - g.origin_world), dg = g.R_local_world * d;
  const Eigen::Vector3d pg = og + t_wall * dg;
  if (!(pg.x() >= g.lo.x() && pg.x() <= g.hi.x() && pg.z() <= g.hi.z())) return;
  int axis;
  const double t_far = t_wall + boxExit(g.lo, g.hi, pg, dg, axis);
  hit.t = t_far;
  hit.normal_local = axisNormal(axis, dg[axis]);
  hit.R_local_world = &g.R_local_world;
  hit.uv = faceUv(og + t_far * dg, axis) + Eigen::Vector2d(1000.0 * g.id, 0);
  hit.id = 100 + g.id;
}

}  // namespace

std::optional<RayHit> World::Impl::castTunnel(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_range,
                                              int& segment_hint) const {
  const auto n = static_cast<int>(segments.size());
  int k = locate(o, segment_hint);
  segment_hint = k;
  LocalHit best;
  best.t = max_range;
  bool found = false;
  double t_enter = 0;
  for (int visited = 0; visited < n; ++visited) {
    const Segment& seg = segments[static_cast<std::size_t>(k)];
    int k_next = -1;
    double t_exit = mitreExit(segments, k, o, d, k_next);
    const Eigen::Vector3d ol = seg.R_local_world * (o - seg.origin_world);
    const Eigen::Vector3d dl = seg.R_local_world * d;
    const double u0 = seg.s0;
    if (t_enter > 0 && !insideProfile(seg.profile, ol + t_enter * dl)) {
      // Entered through a step in the cross-section (end of a wide area).
      best.t = t_enter;
      best.normal_local = Eigen::Vector3d::UnitX();
      best.R_local_world = &seg.R_local_world;
      best.material = Material::concrete_wall;
      best.uv = {(ol + t_enter * dl).y(), (ol + t_enter * dl).z()};
      best.id = 5;
      found = t_enter < max_range;
      break;
    }
    t_exit = std::max(t_exit, t_enter);  // an origin on a mitre plane
    const double t_limit = std::min(best.t, t_exit);
    LocalHit local;
    local.t = t_limit;
    ProfileSurface surface;
    const double t_wall = profileExit(seg.profile, ol, dl, surface);
    if (t_wall < local.t) {
      local = profileHit(seg, ol + t_wall * dl, t_wall, surface);
      if (surface != ProfileSurface::floor) {
        const double cos_incidence = std::max(std::abs(local.normal_local.dot(dl)), 0.3);
        local.t = std::max(t_enter, local.t - roughness(local.uv.x(), local.uv.y()) / cos_incidence);
      }
      if (surface == ProfileSurface::right && seg.gallery >= 0)
        throughGalleryMouth(galleries[static_cast<std::size_t>(seg.gallery)], o, d, t_wall, local);
    }
    const double t_segment = std::min(local.t, t_limit);
    LocalHit objects;
    objects.t = t_segment;
    const Eigen::Vector3d inv = safeInverse(dl);
    castBoxes(segment_boxes.data() + seg.box_begin, segment_boxes.data() + seg.box_end, ol, dl, inv, t_enter, t_segment,
              objects, u0);
    castPipes(segment_pipes.data() + seg.pipe_begin, segment_pipes.data() + seg.pipe_end, ol, dl, t_enter, t_segment,
              objects, u0);
    if (seg.door >= 0) castDoor(door_slabs[static_cast<std::size_t>(seg.door)], ol, dl, t_enter, t_segment, objects);
    if (objects.t < t_segment) {
      objects.R_local_world = &seg.R_local_world;
      best = objects;
      found = true;
    } else if (t_wall < t_limit) {
      best = local;
      found = local.t < max_range;
    }
    if (found || k_next < 0 || t_exit >= max_range) break;
    t_enter = t_exit;
    k = k_next;
  }
  if (!found || best.t > max_range) return std::nullopt;
  return toWorldHit(best, d);
}

std::optional<RayHit> World::Impl::castOpen(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                            double max_range) const {
  LocalHit best;
  best.t = max_range;
  bool found = false;
  if (enclosure) {
    int axis;
    const double t = boxExit(enclosure->lo, enclosure->hi, o, d, axis);
    if (t < best.t) {
      best.t = t;
      best.normal_local = axisNormal(axis, d[axis]);
      best.material = axis == 2 && d.z() < 0 ? Material::floor : enclosure->material;
      best.uv = faceUv(o + t * d, axis);
      best.id = static_cast<std::uint32_t>(axis + (d[axis] > 0 ? 3 : 0));
      found = true;
    }
  }
  if (ground_plane && d.z() < 0 && -o.z() / d.z() < best.t) {
    best.t = -o.z() / d.z();
    best.normal_local = Eigen::Vector3d::UnitZ();
    best.material = Material::ground;
    best.uv = (o + best.t * d).head<2>();
    best.id = 1;
    found = true;
  }
  const Eigen::Vector3d inv = safeInverse(d);
  for (const Box& b : world_boxes) {
    double tn, tf;
    int axis;
    if (!slab(b.lo, b.hi, o, inv, tn, tf, axis) || tn < kEps || tn >= best.t) continue;
    best.t = tn;
    best.normal_local = axisNormal(axis, d[axis]);
    best.material = b.material;
    best.uv = faceUv(o + tn * d, axis);
    best.id = b.id;
    found = true;
  }
  if (!found) return std::nullopt;
  return toWorldHit(best, d);
}

}  // namespace tslam::hal::sim
