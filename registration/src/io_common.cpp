#include "io_common.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace tslam::registration::detail {

namespace {

template <typename T>
T load(const char* bytes) {
  T value;
  std::memcpy(&value, bytes, sizeof(T));  // the host is little-endian (x86-64, aarch64)
  return value;
}

}  // namespace

std::size_t scalarSize(Scalar s) {
  switch (s) {
    case Scalar::Int8:
    case Scalar::UInt8: return 1;
    case Scalar::Int16:
    case Scalar::UInt16: return 2;
    case Scalar::Int32:
    case Scalar::UInt32:
    case Scalar::Float32: return 4;
    case Scalar::Float64: return 8;
  }
  return 0;
}

double readScalar(const char* bytes, Scalar s) {
  switch (s) {
    case Scalar::Int8: return load<std::int8_t>(bytes);
    case Scalar::UInt8: return load<std::uint8_t>(bytes);
    case Scalar::Int16: return load<std::int16_t>(bytes);
    case Scalar::UInt16: return load<std::uint16_t>(bytes);
    case Scalar::Int32: return load<std::int32_t>(bytes);
    case Scalar::UInt32: return load<std::uint32_t>(bytes);
    case Scalar::Float32: return load<float>(bytes);
    case Scalar::Float64: return load<double>(bytes);
  }
  return 0.0;
}

Slot slotOfField(std::string_view name) {
  if (name == "x") return Slot::X;
  if (name == "y") return Slot::Y;
  if (name == "z") return Slot::Z;
  if (name == "nx" || name == "normal_x") return Slot::NX;
  if (name == "ny" || name == "normal_y") return Slot::NY;
  if (name == "nz" || name == "normal_z") return Slot::NZ;
  if (name == "intensity" || name == "scalar_intensity" || name == "reflectance") return Slot::Intensity;
  if (name == "ring") return Slot::Ring;
  if (name == "time" || name == "t" || name == "timestamp") return Slot::Time;
  return Slot::None;
}

CloudBuilder::CloudBuilder(const std::filesystem::path& path, const std::vector<Slot>& present, std::size_t expected) {
  auto has = [&](Slot s) { return std::find(present.begin(), present.end(), s) != present.end(); };
  if (!has(Slot::X) || !has(Slot::Y) || !has(Slot::Z)) fail(path, "no x, y and z fields");
  normals_ = has(Slot::NX) && has(Slot::NY) && has(Slot::NZ);
  intensity_ = has(Slot::Intensity);
  ring_ = has(Slot::Ring);
  time_ = has(Slot::Time);
  out_.cloud.positions.reserve(expected);
}

void CloudBuilder::add(const PointValues& values) {
  const double* v = values.v;
  if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) {
    ++out_.dropped_non_finite;
    return;
  }
  PointCloud& c = out_.cloud;
  c.positions.emplace_back(static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]));
  if (normals_) {
    const Eigen::Vector3f n(static_cast<float>(v[3]), static_cast<float>(v[4]), static_cast<float>(v[5]));
    c.normals.push_back(n.allFinite() ? n : Eigen::Vector3f::Zero());  // zero: "no normal"
  }
  if (intensity_) c.intensities.push_back(static_cast<float>(v[6]));
  if (ring_) c.rings.push_back(static_cast<std::uint16_t>(v[7]));
  if (time_) c.times.push_back(static_cast<float>(v[8]));
}

CloudFile CloudBuilder::finish(std::size_t points_in_file) {
  out_.points_in_file = points_in_file;
  return std::move(out_);
}

void fail(const std::filesystem::path& path, const std::string& what) {
  throw CloudFileError(path.string() + ": " + what);
}

std::string readWholeFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open for reading");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

std::vector<std::string> words(std::string_view line) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
    if (j > i) out.emplace_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

std::optional<double> parseNumber(const std::string& word) {
  const char* begin = word.c_str();
  char* end = nullptr;
  const double value = std::strtod(begin, &end);
  if (end == begin || *end != '\0') return std::nullopt;
  return value;
}

std::optional<std::size_t> parseCount(const std::string& word) {
  if (word.empty() || word.size() > 19) return std::nullopt;  // 19 digits always fit 64 bits
  std::size_t value = 0;
  for (const char c : word) {
    if (c < '0' || c > '9') return std::nullopt;
    value = value * 10 + static_cast<std::size_t>(c - '0');
  }
  return value;
}

bool recordsFit(std::size_t records, std::size_t record_size, std::size_t available) {
  return record_size == 0 ? true : records <= available / record_size;
}

std::size_t plausiblePoints(std::size_t declared, std::size_t available, std::size_t min_bytes) {
  return std::min(declared, available / std::max<std::size_t>(min_bytes, 1) + 1);
}

void writeBody(std::ostream& out, const PointCloud& c, bool binary) {
  out.precision(9);
  std::string record;
  for (std::size_t i = 0; i < c.size(); ++i) {
    std::vector<float> floats(c.positions[i].data(), c.positions[i].data() + 3);
    if (c.hasNormals()) floats.insert(floats.end(), c.normals[i].data(), c.normals[i].data() + 3);
    if (c.hasIntensities()) floats.push_back(c.intensities[i]);
    if (binary) {
      record.clear();
      for (float v : floats) putFloat(record, v);
      if (c.hasRings()) putUInt16(record, c.rings[i]);
      if (c.hasTimes()) putFloat(record, c.times[i]);
      out.write(record.data(), static_cast<std::streamsize>(record.size()));
    } else {
      for (std::size_t k = 0; k < floats.size(); ++k) out << (k ? " " : "") << floats[k];
      if (c.hasRings()) out << " " << c.rings[i];
      if (c.hasTimes()) out << " " << c.times[i];
      out << "\n";
    }
  }
}

void putFloat(std::string& out, float value) {
  char bytes[sizeof(float)];
  std::memcpy(bytes, &value, sizeof(float));
  out.append(bytes, sizeof(float));
}

void putUInt16(std::string& out, std::uint16_t value) {
  char bytes[sizeof(std::uint16_t)];
  std::memcpy(bytes, &value, sizeof(std::uint16_t));
  out.append(bytes, sizeof(std::uint16_t));
}

}  // namespace tslam::registration::detail
