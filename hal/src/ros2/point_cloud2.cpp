// sensor_msgs/msg/PointCloud2 -> LidarScan: the field layout is read from the
// message itself, so any driver's point struct (Velodyne, Ouster, Livox,
// Hesai, a filtered cloud with padding) works without a table of drivers.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>

#include "tslam/hal/ros2/ros2_messages.hpp"

namespace tslam::hal::ros2 {

namespace {

struct FieldReader {
  std::uint32_t offset = 0;
  std::uint8_t datatype = 0;
  bool swap = false;

  double operator()(const std::uint8_t* point) const {
    std::uint8_t raw[8];
    const std::size_t size = pointFieldSize(datatype);
    std::memcpy(raw, point + offset, size);
    if (swap) std::reverse(raw, raw + size);
    switch (static_cast<PointFieldType>(datatype)) {
      case PointFieldType::int8: return as<std::int8_t>(raw);
      case PointFieldType::uint8: return as<std::uint8_t>(raw);
      case PointFieldType::int16: return as<std::int16_t>(raw);
      case PointFieldType::uint16: return as<std::uint16_t>(raw);
      case PointFieldType::int32: return as<std::int32_t>(raw);
      case PointFieldType::uint32: return as<std::uint32_t>(raw);
      case PointFieldType::float32: return as<float>(raw);
      case PointFieldType::float64: return as<double>(raw);
    }
    return 0.0;
  }
  bool integer() const noexcept {
    return datatype != static_cast<std::uint8_t>(PointFieldType::float32) &&
           datatype != static_cast<std::uint8_t>(PointFieldType::float64);
  }

 private:
  template <typename T>
  static double as(const std::uint8_t* raw) {
    T v;
    std::memcpy(&v, raw, sizeof v);
    return static_cast<double>(v);
  }
};

std::optional<FieldReader> field(const PointCloud2& cloud, std::initializer_list<const char*> names) {
  for (const char* name : names)
    for (const PointField& f : cloud.fields) {
      if (f.name != name) continue;
      const std::size_t size = pointFieldSize(f.datatype);
      if (size == 0)
        throw CdrError("PointCloud2 field '" + f.name + "': unknown datatype " + std::to_string(f.datatype));
      if (std::size_t{f.offset} + size > cloud.point_step)
        throw CdrError("PointCloud2 field '" + f.name + "' at offset " + std::to_string(f.offset) +
                       " lies outside the point_step of " + std::to_string(cloud.point_step) + " bytes");
      return FieldReader{f.offset, f.datatype, cloud.is_bigendian};
    }
  return std::nullopt;
}

FieldReader requiredField(const PointCloud2& cloud, const char* name) {
  if (auto f = field(cloud, {name})) return *f;
  std::string have;
  for (const PointField& f : cloud.fields) have += (have.empty() ? "" : ", ") + f.name;
  throw CdrError(std::string("PointCloud2 has no '") + name + "' field (fields: " + (have.empty() ? "none" : have) +
                 ")");
}

void checkSize(const PointCloud2& cloud) {
  const std::uint64_t points = std::uint64_t{cloud.width} * cloud.height;
  if (points > 0 && cloud.point_step == 0) throw CdrError("PointCloud2 point_step is 0");
  const std::uint64_t row_bytes = std::uint64_t{cloud.width} * cloud.point_step;
  const std::uint64_t row_step = std::max<std::uint64_t>(cloud.row_step, row_bytes);
  const std::uint64_t needed = cloud.height == 0 ? 0 : row_step * (cloud.height - 1) + row_bytes;
  if (needed > cloud.data.size())
    throw CdrError("PointCloud2 of " + std::to_string(cloud.width) + " x " + std::to_string(cloud.height) +
                   " points of " + std::to_string(cloud.point_step) + " bytes needs " + std::to_string(needed) +
                   " data bytes, has " + std::to_string(cloud.data.size()));
}

// Per-point times in seconds after the header stamp (see the header's rules).
double relativeTime_s(double value, bool integer, double stamp_s) {
  if (integer) {
    if (value > 1e15) return (value - stamp_s * 1e9) * 1e-9;
    return value * 1e-9;
  }
  if (value > 1e5) return value - stamp_s;
  return value;
}

}  // namespace

CloudConversion toLidarScan(const PointCloud2& cloud) {
  checkSize(cloud);
  const FieldReader x = requiredField(cloud, "x"), y = requiredField(cloud, "y"), z = requiredField(cloud, "z");
  const auto intensity = field(cloud, {"intensity", "reflectivity"});
  const auto ring = field(cloud, {"ring", "channel", "line"});
  const auto time = field(cloud, {"time", "t", "timestamp"});
  const std::uint64_t row_bytes = std::uint64_t{cloud.width} * cloud.point_step;
  const std::uint64_t row_step = std::max<std::uint64_t>(cloud.row_step, row_bytes);
  // Absolute times: relative to the stamp in double, where a float's 1e9 s would lose the microseconds.
  const double stamp_s = toSeconds(cloud.header.stamp);

  CloudConversion out;
  out.has_point_time = time.has_value();
  std::vector<double> times_s;
  out.scan.points.reserve(std::size_t{cloud.width} * cloud.height);
  for (std::uint32_t row = 0; row < cloud.height; ++row) {
    for (std::uint32_t col = 0; col < cloud.width; ++col) {
      const std::uint8_t* p = cloud.data.data() + row * row_step + std::uint64_t{col} * cloud.point_step;
      LidarPoint point;
      point.x = static_cast<float>(x(p));
      point.y = static_cast<float>(y(p));
      point.z = static_cast<float>(z(p));
      if (!std::isfinite(point.x) || !std::isfinite(point.y) || !std::isfinite(point.z)) {
        ++out.dropped_points;
        continue;
      }
      if (intensity) point.intensity = static_cast<float>((*intensity)(p));
      if (ring) point.ring = static_cast<std::uint16_t>(std::clamp((*ring)(p), 0.0, 65535.0));
      if (time) times_s.push_back(relativeTime_s((*time)(p), time->integer(), stamp_s));
      out.scan.points.push_back(point);
    }
  }
  double first_s = 0.0;
  for (const double t : times_s) first_s = std::min(first_s, t);
  out.scan.stamp = cloud.header.stamp + fromSeconds(first_s);
  for (std::size_t i = 0; i < times_s.size(); ++i)
    out.scan.points[i].time_offset_s = static_cast<float>(times_s[i] - first_s);
  return out;
}

}  // namespace tslam::hal::ros2
